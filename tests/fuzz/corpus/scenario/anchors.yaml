name: a
subject: &s {height: 1.75, mass: 70, sex: male}
x: *s
motion:
  - &m {type: squat, duration: 4}
  - *m

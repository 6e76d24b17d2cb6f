name: bad
motion: [{type: squat, duration: 2}

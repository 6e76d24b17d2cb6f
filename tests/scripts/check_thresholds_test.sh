#!/usr/bin/env bash
# Self-test of scripts/check_thresholds.py on a generated git repository: tightening passes; a
# value that goes up after the baseline fails naming the commit, scenario, metric and both values,
# whether committed, only in the working tree, or back up to the old value after a tightening;
# a dropped line fails while its yaml exists; moving the baseline to the commit before a
# re-measurement lets the values go up once; a baseline that is not in the history fails.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
script="$here/../../scripts/check_thresholds.py"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_thresholds_test: $*"; exit 1; }

repo="$tmp/repo"
mkdir -p "$repo/scenarios/ci"
cd "$repo"
git init -q
git config user.email test@example.invalid
git config user.name test
commit() { git add -A && git commit -q -m "$1"; }
echo "thresholds: {mpjpe_cm: 5}" > scenarios/ci/ci_a.yaml
echo "thresholds: {mpjpe_cm: 3}" > scenarios/ci/ci_b.yaml
commit "before the ledger"
base=$(git rev-parse HEAD)
# ledger BASELINE A B: writes the ledger with those values
ledger() { printf '# ledger\nbaseline %s\n\nci_a mpjpe_cm %s\nci_b mpjpe_cm %s\n' "$1" "$2" "$3" \
  > scenarios/ci/thresholds.ledger; }
run() { set +e; out=$(python3 "$script" "$repo" 2>&1); rc=$?; set -e; }

ledger "$base" 5 3
commit "ledger"
run
[ "$rc" -eq 0 ] || fail "a fresh ledger failed: $out"

ledger "$base" 4.5 3
commit "tighten ci_a"
run
[ "$rc" -eq 0 ] || fail "a tightening failed: $out"

# up in the working tree only, then committed: both fail, naming what went up
ledger "$base" 4.5 3.2
run
[ "$rc" -ne 0 ] || fail "a loosening in the working tree passed"
grep -q "the working tree: ci_b mpjpe_cm went up from 3 (commit [0-9a-f]*) to 3.2" <<< "$out" ||
  fail "working-tree loosening not named: $out"
good=$(git rev-parse HEAD)
commit "loosen ci_b"
loosen=$(git rev-parse --short=12 HEAD)
run
[ "$rc" -ne 0 ] || fail "a committed loosening passed"
grep -q "commit $loosen: ci_b mpjpe_cm went up from 3 " <<< "$out" || fail "commit not named: $out"
# a loosening stays in the history: undoing it in a later commit still fails
ledger "$base" 4.5 3
commit "undo"
run
[ "$rc" -ne 0 ] || fail "a loosening undone later passed"
git reset -q --hard "$good"

# ci_a back up to its first value 5 (above the lowest, 4.5): fails
ledger "$base" 5 3
commit "ci_a back to its old value"
run
[ "$rc" -ne 0 ] || fail "going back up to an older, higher value passed"
grep -q "ci_a mpjpe_cm went up from 4.5 " <<< "$out" || fail "return to the old value not named: $out"
git reset -q --hard "$good"

# a dropped line fails while the yaml exists, passes once the scenario is gone
printf '# ledger\nbaseline %s\n\nci_a mpjpe_cm 4.5\n' "$base" > scenarios/ci/thresholds.ledger
run
[ "$rc" -ne 0 ] || fail "a dropped line passed"
grep -q "the line ci_b mpjpe_cm was dropped" <<< "$out" || fail "dropped line not named: $out"
git rm -q scenarios/ci/ci_b.yaml
run
[ "$rc" -eq 0 ] || fail "dropping the line of a removed scenario failed: $out"
git checkout -q HEAD -- scenarios

# the re-measurement: values go up in the commit that moves the baseline to its parent
ledger "$(git rev-parse HEAD)" 7 4
commit "re-measure with body variation"
run
[ "$rc" -eq 0 ] || fail "a re-measurement that moved the baseline failed: $out"
ledger "$(git rev-parse HEAD~1)" 7 4.1
run
[ "$rc" -ne 0 ] || fail "a loosening after the new baseline passed"

# malformed lines and unknown baselines
ledger "0123456789abcdef0123456789abcdef01234567" 7 4
run
[ "$rc" -ne 0 ] || fail "an unknown baseline passed"
grep -q "not in this clone's history" <<< "$out" || fail "unknown baseline not explained: $out"
printf 'baseline %s\nci_a mpjpe_cm lots\n' "$(git rev-parse HEAD~1)" > scenarios/ci/thresholds.ledger
run
[ "$rc" -ne 0 ] || fail "a malformed value passed"
grep -q "thresholds.ledger:2: 'lots' is not a number" <<< "$out" || fail "malformed line not named: $out"
echo "check_thresholds_test: passed"

#!/usr/bin/env python3
"""Checks from git history that no ci regression threshold went up after the ledger's baseline.

scenarios/ci/thresholds.ledger holds every threshold of scenarios/ci/*.yaml (`scenario metric
value` lines) and a `baseline <commit>` line. This script reads the ledger of every commit after
the baseline on the first-parent history of HEAD, oldest first, then the working tree's, and fails
naming the commit, the scenario, the metric and both values when a value is above the lowest value
an earlier version (after the baseline) gave it, or when a line disappears while its scenario's
yaml is still there. That yaml and ledger agree is tests/sim/threshold_ledger_test.cc's check.

Usage: check_thresholds.py [REPO_ROOT]   (default: the checkout this script lies in)
Without a .git (a source tarball) only the working tree's ledger is parsed, and the script says so.
"""
import os
import re
import subprocess
import sys

LEDGER = "scenarios/ci/thresholds.ledger"
SUITE = "scenarios/ci"


class LedgerError(Exception):
    pass


def parse_ledger(text, where):
    """Returns (baseline or None, {(scenario, metric): value}); raises LedgerError naming the line."""
    baseline = None
    values = {}
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split()
        if words[0] == "baseline":
            if len(words) != 2 or not re.fullmatch(r"[0-9a-f]{7,40}", words[1]):
                raise LedgerError(f"{where}:{number}: 'baseline' takes one commit id, got '{line}'")
            if baseline is not None:
                raise LedgerError(f"{where}:{number}: a second 'baseline' line")
            baseline = words[1]
            continue
        if len(words) != 3:
            raise LedgerError(f"{where}:{number}: expected 'scenario metric value', got '{line}'")
        try:
            value = float(words[2])
        except ValueError:
            raise LedgerError(f"{where}:{number}: '{words[2]}' is not a number") from None
        if not value >= 0 or value == float("inf"):
            raise LedgerError(f"{where}:{number}: threshold {words[2]} is not a finite value >= 0")
        key = (words[0], words[1])
        if key in values:
            raise LedgerError(f"{where}:{number}: {words[0]} {words[1]} listed twice")
        values[key] = value
    return baseline, values


def git(root, *args, check=True):
    r = subprocess.run(["git", "-C", root, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise LedgerError(f"git {' '.join(args)}: {r.stderr.strip()}")
    return r


def show(root, commit, path):
    r = git(root, "show", f"{commit}:{path}", check=False)
    return r.stdout if r.returncode == 0 else None


def check(root):
    ledger_path = os.path.join(root, LEDGER)
    if not os.path.isfile(ledger_path):
        raise LedgerError(f"{ledger_path}: missing (the ledger of the ci thresholds)")
    with open(ledger_path, encoding="utf-8") as f:
        baseline, current = parse_ledger(f.read(), LEDGER)
    if baseline is None:
        raise LedgerError(f"{LEDGER}: no 'baseline <commit>' line")
    if not current:
        raise LedgerError(f"{LEDGER}: no thresholds")
    inside = git(root, "rev-parse", "--is-inside-work-tree", check=False)
    if inside.returncode != 0 or inside.stdout.strip() != "true":
        print(f"check_thresholds: {root} is not a git checkout: only the ledger's format was checked")
        return []
    shallow = git(root, "rev-parse", "--is-shallow-repository", check=False).stdout.strip() == "true"
    if shallow and git(root, "cat-file", "-e", f"{baseline}^{{commit}}", check=False).returncode != 0:
        # a shallow clone cannot show the history; the ledger test still holds the yaml files to it
        print(f"check_thresholds: {root} is a shallow clone without the baseline {baseline}: "
              "only the ledger's format was checked (git fetch --unshallow for the history)")
        return []
    if git(root, "cat-file", "-e", f"{baseline}^{{commit}}", check=False).returncode != 0:
        raise LedgerError(f"{LEDGER}: baseline {baseline} is not in this clone's history "
                          "(a shallow clone? fetch the full history: git fetch --unshallow)")
    if git(root, "merge-base", "--is-ancestor", baseline, "HEAD", check=False).returncode != 0:
        raise LedgerError(f"{LEDGER}: baseline {baseline} is not an ancestor of HEAD")
    commits = git(root, "rev-list", "--first-parent", "--reverse", f"{baseline}..HEAD").stdout.split()

    problems = []
    lowest = {}  # (scenario, metric) -> (value, commit that set it)

    def visit(values, label, yaml_exists):
        for key, value in sorted(values.items()):
            if key in lowest and value > lowest[key][0]:
                problems.append(f"{label}: {key[0]} {key[1]} went up from {lowest[key][0]:g} "
                                f"({lowest[key][1]}) to {value:g}: a ci threshold only goes down")
            if key not in lowest or value < lowest[key][0]:
                lowest[key] = (value, label)
        for key in sorted(set(lowest) - set(values)):
            if yaml_exists(key[0]):
                problems.append(f"{label}: the line {key[0]} {key[1]} was dropped while "
                                f"{SUITE}/{key[0]}.yaml exists: a dropped threshold is a loosened one")

    for commit in commits:
        text = show(root, commit, LEDGER)
        if text is None:
            continue
        label = f"commit {commit[:12]}"
        _, values = parse_ledger(text, f"{label}:{LEDGER}")
        visit(values, label,
              lambda name, c=commit: show(root, c, f"{SUITE}/{name}.yaml") is not None)
    visit(current, "the working tree",
          lambda name: os.path.isfile(os.path.join(root, SUITE, f"{name}.yaml")))
    print(f"check_thresholds: {len(current)} thresholds, {len(commits)} commits after baseline "
          f"{baseline[:12]}, {len(problems)} problems")
    return problems


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    try:
        problems = check(os.path.abspath(root))
    except LedgerError as e:
        print(f"check_thresholds: {e}", file=sys.stderr)
        return 1
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

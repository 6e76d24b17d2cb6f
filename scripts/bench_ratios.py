#!/usr/bin/env python3
"""Reads the JSON output of bench/speed_bench and prints its figures as a Markdown table: each
benchmark's CPU time per frame (or per call), frames per second, and the same time as a multiple
of one evaluation of the IK objective measured in the same run, so that runs on different machines
compare; then the speed targets of issue 12 with what the run gave.

    build/bench/speed_bench --benchmark_repetitions=3 --benchmark_out=speed.json \\
        --benchmark_out_format=json
    python3 scripts/bench_ratios.py speed.json [--default-method forcecap]

With repetitions the median is used (the _median rows when the run kept only aggregates)."""
import argparse
import json
import statistics
import sys

OBJECTIVE = "BM_IkObjectiveEvaluate"
GAUSS_NEWTON_ONLY = "BM_Pipeline/gauss_newton+no_cleanup"
TARGET_DEFAULT_FPS = 1000.0
TARGET_GAUSS_NEWTON_FPS = 10000.0
TARGET_RIG_REALTIME = 20.0


def per_item_us(row):
    """CPU microseconds per frame (or per call) of one result row."""
    for key in ("us_per_frame", "us_per_call"):
        if key in row:
            return float(row[key])
    return None


def collect(rows):
    """benchmark name -> median of each field used here over its repetitions."""
    runs, medians = {}, {}
    for row in rows:
        if row.get("error_occurred"):
            sys.exit(f"bench_ratios: {row['name']} failed: {row.get('error_message', '')}")
        if row.get("run_type") == "aggregate":
            if row.get("aggregate_name") == "median":
                medians[row["run_name"]] = row
            continue
        runs.setdefault(row.get("run_name", row["name"]), []).append(row)
    out = {}
    for name, group in runs.items():
        merged = {}
        for key in ("us_per_frame", "us_per_call", "realtime_factor", "realtime_factor_cpu"):
            values = [float(r[key]) for r in group if key in r]
            if values:
                merged[key] = statistics.median(values)
        merged["repetitions"] = len(group)
        out[name] = merged
    for name, row in medians.items():
        merged = out.setdefault(name, {})
        for key in ("us_per_frame", "us_per_call", "realtime_factor", "realtime_factor_cpu"):
            if key in row:
                merged[key] = float(row[key])
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("json", help="speed_bench --benchmark_out file (JSON)")
    parser.add_argument("--default-method", default="forcecap",
                        help="the default method's word, for its target (default: forcecap)")
    args = parser.parse_args()
    try:
        with open(args.json, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"bench_ratios: cannot read {args.json}: {e}")
    figures = collect(doc.get("benchmarks", []))
    if OBJECTIVE not in figures or "us_per_call" not in figures[OBJECTIVE]:
        sys.exit(f"bench_ratios: {args.json} has no {OBJECTIVE} row: run speed_bench whole")
    unit = figures[OBJECTIVE]["us_per_call"]

    ctx = doc.get("context", {})
    print(f"machine: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} CPUs at "
          f"{ctx.get('mhz_per_cpu', '?')} MHz, load average {ctx.get('load_avg', '?')}; "
          f"one objective evaluation = {unit:.2f} us\n")
    print("| benchmark | us per frame | frames/s | objective evaluations |")
    print("|---|---:|---:|---:|")
    for name, f in figures.items():
        us = f.get("us_per_frame", f.get("us_per_call"))
        if us is None:
            continue
        print(f"| `{name}` | {us:.2f} | {1e6 / us:,.0f} | {us / unit:.1f} |")
    # the rig's name carries its fixed iteration count (BM_Rig/iterations:1)
    rig = next((f for name, f in figures.items() if name.split("/")[0] == "BM_Rig"), {})
    if "realtime_factor" in rig:
        print(f"\nrig: {rig['realtime_factor']:.1f} x real time (wall), "
              f"{rig.get('realtime_factor_cpu', float('nan')):.1f} x (thread CPU)")

    print("\n| target | wanted | measured | objective evaluations per frame | met |")
    print("|---|---:|---:|---:|---|")
    for label, name, wanted in (
            (f"default method ({args.default_method})", f"BM_Pipeline/{args.default_method}",
             TARGET_DEFAULT_FPS),
            ("Gauss-Newton only", GAUSS_NEWTON_ONLY, TARGET_GAUSS_NEWTON_FPS)):
        us = figures.get(name, {}).get("us_per_frame")
        if us is None:
            print(f"| {label} | >= {wanted:,.0f} frames/s | not in the run | | |")
            continue
        fps = 1e6 / us
        print(f"| {label} | >= {wanted:,.0f} frames/s | {fps:,.0f} frames/s | {us / unit:.1f} | "
              f"{'yes' if fps >= wanted else 'NO'} |")
    if "realtime_factor" in rig:
        r = rig["realtime_factor"]
        cpu = rig.get("realtime_factor_cpu", float("nan"))
        print(f"| rig | >= {TARGET_RIG_REALTIME:.0f} x real time | {r:.1f} x wall "
              f"({cpu:.1f} x thread CPU) | | {'yes' if r >= TARGET_RIG_REALTIME else 'NO'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

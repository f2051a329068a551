#!/usr/bin/env python3
"""Checks the CH solver's iteration bounds on monitor CSVs (-mon_file) of adaptive runs.

For each run the steps are grouped by step size, one group per decade of dt. In every group
GMRES must need at most --krylov iterations per Newton iteration and Newton at most --newton
iterations per step on average (rejected steps count, as their iterations are spent too).

    check_solver_bound.py [--krylov 15] [--newton 4] run1.csv [run2.csv ...]

Prints one table row per run and dt decade; exits non-zero if any group breaks a bound.
"""
import argparse
import csv
import math
import sys


def groups(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = {}
    for prev, row in zip(rows, rows[1:]):
        dt = float(row["dt"]) if float(row["dt"]) > 0 else float(prev["dt"])
        step_dt = float(row["time"]) - float(prev["time"])  # the step taken (dt is the next one)
        if step_dt <= 0:
            continue
        decade = math.floor(math.log10(step_dt))
        g = out.setdefault(decade, [0, 0, 0])
        g[0] += 1 + int(row["rejections"]) - int(prev["rejections"])
        g[1] += int(row["newton_its"]) - int(prev["newton_its"])
        g[2] += int(row["krylov_its"]) - int(prev["krylov_its"])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--krylov", type=float, default=15.0, help="GMRES iterations per Newton iteration, at most")
    ap.add_argument("--newton", type=float, default=4.0, help="Newton iterations per step, at most")
    ap.add_argument("--min-decades", type=int, default=1, help="each run must cover at least this many dt decades")
    ap.add_argument("csv", nargs="+")
    args = ap.parse_args()
    ok = True
    print(f"{'run':40s} {'dt decade':>10s} {'steps':>6s} {'Newton/step':>12s} {'GMRES/Newton':>13s}")
    for path in args.csv:
        g = groups(path)
        if len(g) < args.min_decades:
            print(f"{path}: only {len(g)} dt decade(s), {args.min_decades} needed")
            ok = False
        for decade in sorted(g):
            steps, newton, krylov = g[decade]
            per_step = newton / steps
            per_newton = krylov / newton if newton else 0.0
            bad = per_step > args.newton or per_newton > args.krylov
            ok &= not bad
            print(f"{path[-40:]:40s} {'1e%+d' % decade:>10s} {steps:6d} {per_step:12.2f} {per_newton:13.2f}{'  FAIL' if bad else ''}")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Checks a Landau-Ginzburg run's monitor CSV (-mon_file) against what its physics allows.

usage: check_lg_run.py CSV [--phi-bound B] [--min-rejections K] [--after T]

- the free energy never exceeds its value at t = T us (default 1) after that time (LG with the
  exact composition-stat is a gradient flow on the set of fixed total composition);
- the composition drifts by at most 1e-10 of sum |phi0| at every accepted step;
- |phi| <= B at every accepted step (default 1.35);
- with --min-rejections K, at least K steps were rejected (a deliberately poor solve must be
  rejected, not accepted).
Prints PASS or the first violation and exits non-zero.
"""
import csv
import sys


def main():
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    path, bound, min_rej, after = args[0], 1.35, None, 1.0
    if "--after" in args:
        after = float(args[args.index("--after") + 1])
    if "--phi-bound" in args:
        bound = float(args[args.index("--phi-bound") + 1])
    if "--min-rejections" in args:
        min_rej = int(args[args.index("--min-rejections") + 1])
    rows = list(csv.DictReader(open(path)))
    if len(rows) < 3:
        sys.exit(f"FAIL: {path} has {len(rows)} rows")
    t = [float(r["time"]) for r in rows]
    e = [float(r["energy"]) for r in rows]
    e1 = next((e[i] for i in range(len(t)) if t[i] >= after), None)
    if e1 is None:
        sys.exit(f"FAIL: the run did not reach t = {after:g} us")
    worst = max(e[i] - e1 for i in range(len(t)) if t[i] >= after)
    drift = max(abs(float(r["composition_drift"])) for r in rows)
    lo = min(float(r["phi_min"]) for r in rows)
    hi = max(float(r["phi_max"]) for r in rows)
    rej = int(float(rows[-1]["rejections"]))
    print(f"{len(rows)} rows to t = {t[-1]:g} us: max E - E({after:g}) after t = {after:g}: {worst:.3e}, "
          f"drift {drift:.2e}, phi in [{lo:.4f}, {hi:.4f}], {rej} rejected")
    if worst > 1e-12 * max(1.0, abs(e1)):
        sys.exit(f"FAIL: the energy rose above its value at t = {after:g} us by {worst:.3e}")
    if drift > 1e-10:
        sys.exit(f"FAIL: the composition drifted by {drift:.2e} of sum |phi0|")
    if max(-lo, hi) > bound:
        sys.exit(f"FAIL: phi left [-{bound}, {bound}]")
    if min_rej is not None and rej < min_rej:
        sys.exit(f"FAIL: {rej} rejected steps, expected at least {min_rej}")
    print("PASS")


if __name__ == "__main__":
    main()

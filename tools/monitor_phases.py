#!/usr/bin/python3
"""Phase table of a run from its monitor file (-mon_file): steps, rejections, Newton and Krylov
iterations and wall time between given times, from the file's cumulative counts. Each phase ends
at the last row at or before the given time.

Usage: monitor_phases.py MONITOR.csv T0,T1,...   (times in us)
"""
import csv
import sys


def main(path, times):
    rows = list(csv.DictReader(open(path)))
    if not rows:
        sys.exit(f"{path}: no rows")

    def at(t):
        best = rows[0]
        for r in rows:
            if float(r["time"]) <= t + 1e-9:
                best = r
        return best

    print("| t [us] | steps | rejected | Newton | Krylov | Krylov/Newton | wall [s] | s/step |")
    print("|---|---|---|---|---|---|---|---|")
    prev = None
    for t in times:
        r = at(t)
        if prev is not None and r is not prev:
            d = {k: int(r[k]) - int(prev[k]) for k in ("step", "rejections", "newton_its", "krylov_its")}
            wall = float(r["wall"]) - float(prev["wall"])
            print(f"| {float(prev['time']):.4g}-{float(r['time']):.4g} | {d['step']} | {d['rejections']} | {d['newton_its']} | "
                  f"{d['krylov_its']} | {d['krylov_its'] / max(d['newton_its'], 1):.1f} | {wall:.0f} | {wall / max(d['step'], 1):.1f} |")
        prev = r
    last = rows[-1]
    print(f"whole file: t = {last['time']} us, {last['step']} steps, {last['rejections']} rejected, {last['newton_its']} Newton, "
          f"{last['krylov_its']} Krylov, {float(last['wall']):.0f} s")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], [float(x) for x in sys.argv[2].split(",")])

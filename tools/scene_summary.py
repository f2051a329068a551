#!/usr/bin/python3
"""Summarise monitor CSVs of static scenes: free energy at chosen times, final drift.
Usage: tools/scene_summary.py docs/data/smooth-static-ch.csv docs/data/smooth-static-lg.csv ..."""
import csv
import sys

TIMES = [0.0, 1.0, 10.0, 100.0, 700.0]


def at(rows, t):
    best = min(rows, key=lambda r: abs(float(r["time"]) - t))
    return float(best["energy"]), float(best["time"])


print("| run | " + " | ".join(f"E(t={t:g} us)" for t in TIMES) + " | final drift |")
print("|---|" + "---|" * (len(TIMES) + 1))
for path in sys.argv[1:]:
    with open(path) as f:
        rows = list(csv.DictReader(f))
    name = path.rsplit("/", 1)[-1].removesuffix(".csv")
    cells = [f"{at(rows, t)[0]:.2f}" for t in TIMES]
    print(f"| {name} | " + " | ".join(cells) + f" | {float(rows[-1]['composition_drift']):.1e} |")

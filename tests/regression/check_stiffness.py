#!/usr/bin/python3
"""Checks a -study stiffness CSV: for each Jacobian row the rightmost eigenvalue lies within --tol
(relative) of the sphere's exact rate, and none grows where the sphere's every mode decays.
Usage: check_stiffness.py STIFFNESS.csv [--tol 1e-3] [--dynamics CH]"""
import argparse
import csv
import sys

ap = argparse.ArgumentParser()
ap.add_argument('csv')
ap.add_argument('--tol', type=float, default=1e-3)
ap.add_argument('--dynamics', default='CH')
a = ap.parse_args()
ok, rows = True, [r for r in csv.DictReader(open(a.csv)) if r['dynamics'] == a.dynamics]
for r in rows:
    right, sphere = float(r['jac_right']), float(r['jac_right_sphere'])
    rel = abs(right - sphere) / abs(sphere)
    spurious = right > 0 and sphere <= 0
    print('N = %s %s: rightmost %.8g, sphere %.8g, relative difference %.2e%s' %
          (r['n'], r['operator'], right, sphere, rel, ' (a spurious growing mode)' if spurious else ''))
    ok &= rel <= a.tol and not spurious
print('PASS' if ok and rows else 'FAIL')
sys.exit(0 if ok and rows else 1)

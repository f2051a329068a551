#!/usr/bin/python3
"""Compares a spamguv run of PFHub benchmark 1 with an independent reference.

Usage: tools/pfhub_compare.py MONITOR.csv REFERENCE.txt [--times 100,1000] [--tol 0.01]
                              [--drift 1e-12] [--table]

MONITOR.csv is the run's -mon_file (columns time, energy, composition_drift); the pfhub scenes land
on the benchmark's output times exactly (-ts_time_span). REFERENCE.txt is
docs/data/pfhub1a_reference.txt or docs/data/pfhub1d_reference.txt: its first block of numeric
rows has the columns time, energy. The run passes when F is within --tol (relative) of the
reference at every --times entry, the free energy never rises between accepted steps, and the
composition drifts by at most --drift of sum |c0|. Prints a table and PASS or FAIL.
"""
import argparse
import csv
import sys


def read_reference(path):
    ref, started = {}, False
    for line in open(path):
        s = line.strip()
        if not s or s.startswith('#'):
            if started:  # the first block ends at the next comment or blank line
                break
            continue
        parts = s.split()
        try:
            t, e = float(parts[0]), float(parts[1])
        except (ValueError, IndexError):
            if started:
                break
            continue
        started = True
        ref[t] = e
    return ref


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('monitor')
    ap.add_argument('reference')
    ap.add_argument('--times', default='100,1000')
    ap.add_argument('--tol', type=float, default=0.01)
    ap.add_argument('--drift', type=float, default=1e-12)
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.monitor)))
    ref = read_reference(a.reference)
    ok = True
    print('%10s %14s %14s %10s' % ('time', 'F spamguv', 'F reference', 'rel diff'))
    for t in [float(x) for x in a.times.split(',')]:
        hit = [r for r in rows if abs(float(r['time']) - t) <= 1e-9 * max(1.0, t)]
        if not hit or t not in ref:
            print('%10g  missing in %s' % (t, 'the run' if not hit else 'the reference'))
            ok = False
            continue
        f, fr = float(hit[-1]['energy']), ref[t]
        d = (f - fr) / fr
        print('%10g %14.6f %14.6f %+9.3f%%' % (t, f, fr, 100 * d))
        ok &= abs(d) <= a.tol
    energy = [float(r['energy']) for r in rows]
    rises = sum(1 for x, y in zip(energy, energy[1:]) if y > x)
    drift = max(float(r['composition_drift']) for r in rows)
    print('energy rises between accepted steps: %d; largest composition drift %.2e' % (rises, drift))
    ok &= rises == 0 and drift <= a.drift
    print('PASS' if ok else 'FAIL')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())

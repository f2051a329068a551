#!/usr/bin/python3
"""The equilibrium mode spectrum of the thermal-noise test against fluctuation-dissipation theory.

Usage: tools/plot_noise_spectrum.py DATA_PREFIX OUT.png
  DATA_PREFIX: the files DATA_PREFIX_{theta_ch,cn_ch,beuler_ch,theta_lg}.txt that
  SPAMGUV_NOISE_SPECTRUM=DATA_PREFIX build/tests/statistics_tests writes (mode, lambda_k,
  measured <a_k^2>, kT / (V'' + kappa lambda_k)). Backward Euler's expected spectrum is that times
  2 / (2 + r dt), r = M lambda (V'' + kappa lambda), with the test's M = 1, V'' = 8, kappa = 1, dt = 0.3.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    pre, out = sys.argv[1:]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    runs = [("theta_ch", "CH, midpoint", "o"), ("cn_ch", "CH, trapezoidal", "s"),
            ("beuler_ch", "CH, backward Euler", "^"), ("theta_lg", "LG, midpoint", "x")]
    for tag, label, marker in runs:
        d = np.loadtxt(f"{pre}_{tag}.txt")[1:]  # mode 0 is the conserved (CH) or projected (LG) mean
        ax.plot(d[:, 1], d[:, 2], marker, ms=4, mfc="none", label=label)
    d = np.loadtxt(f"{pre}_theta_ch.txt")[1:]
    lam = np.linspace(d[:, 1].min(), d[:, 1].max(), 200)
    theory = 1e-3 / (8.0 + lam)
    ax.plot(lam, theory, "k-", lw=1.2, label="kT / (V'' + kappa lambda)")
    rate = lam * (8.0 + lam)
    ax.plot(lam, theory * 2 / (2 + rate * 0.3), "k--", lw=1.0, label="backward Euler, x 2/(2 + r dt)")
    ax.set_xlabel("lambda_k of -L [1/um^2]")
    ax.set_ylabel("<a_k^2>")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.set_title("sphere R = 5 um, N = 642, kT = 1e-3: 120 modes", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()

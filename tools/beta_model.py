#!/usr/bin/env python3
"""The choice of beta in the Hessian CH preconditioner, on the constant-coefficient model.

The BDF step's Jacobian is J = shift W + M K W^-1 H with H = kappa K + W D, and the
preconditioner is P = M (K + alpha W) W^-1 (H + kappa beta W) with alpha beta = shift / (M kappa).
Then P - J = M kappa (alpha + beta) K + M alpha W D exactly. With D = d constant the two commute,
and on an eigenvector of W^-1 K (eigenvalue a >= 0) P^-1 J is the number

    r(a) = N / (N + e),  N = p + a (a + delta),  e = (alpha + beta) a + alpha delta,

where p = shift / (M kappa) and delta = d / kappa (the smallest eigenvalue of the pencil (H, W)
over kappa). The factor H + kappa beta W is definite for beta > -delta, and the step itself is
solvable for p > delta^2 / 4. GMRES converges as fast as the spread max r / min r is small.

The script compares, for delta < 0, the beta that minimises the spread with the two rules:
  sum: beta = sqrt(p) + max(0, -delta)  (-ch_hessian_spectral, the program's rule)
  max: beta = max(sqrt(p), -delta)      (the smallest beta that keeps the factor definite
                                        and the Bosch, Kay, Stoll and Wathen balance)
Run: python3 tools/beta_model.py  (docs/performance.md, "Why beta adds the Bosch term").
"""
import numpy as np

A = np.concatenate([[0.0], np.logspace(-8, 8, 40001)])


def spread(p, delta, beta):
    alpha = p / beta
    n = p + A * (A + delta)
    r = n / (n + (alpha + beta) * A + alpha * delta)
    return r.max() / r.min()


def main():
    print("| delta = lambda_min / kappa | p = shift / (M kappa) | beta optimal | spread | "
          "beta sum | spread | beta max | spread |")
    print("|---|---|---|---|---|---|---|---|")
    for delta in [-0.4, -0.05, -0.005, -0.0005]:
        for p in [1e2, 1.0, 1e-2, 1e-3, 1e-4, 1e-6]:
            # at or near the stability edge p = delta^2 / 4, below which no step is solvable
            if p <= 1.05 * delta * delta / 4:
                continue
            betas = np.logspace(np.log10(-delta) + 1e-9, 3, 4000)
            k = [spread(p, delta, b) for b in betas]
            i = int(np.argmin(k))
            s = np.sqrt(p) - delta
            m = max(np.sqrt(p), -delta * (1 + 1e-4))
            print("| %g | %g | %.3g | %.3g | %.3g | %.3g | %.3g | %.3g |" %
                  (delta, p, betas[i], k[i], s, spread(p, delta, s), m, spread(p, delta, m)))


if __name__ == "__main__":
    main()

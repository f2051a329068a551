// Spectra of the assembled operators with SLEPc: eigenpairs nearest a target (shift-and-invert)
// and extreme eigenvalues, for verification against exact spectra and for stiffness estimates.
#pragma once

#include <petscmat.h>

#include <vector>

namespace spamguv {

/// The eigenpair of a (real spectrum expected) nearest target; v must have a's layout.
/// symmetric selects the Hermitian solver.
PetscErrorCode NearestEigenpair(Mat a, double target, bool symmetric, double *lambda, Vec v);

/// Eigenvalue of largest magnitude (real part) of a; imag (may be nullptr) gets its imaginary part.
PetscErrorCode LargestMagnitudeEigenvalue(Mat a, bool symmetric, double *lambda,
                                          double *imag = nullptr);

/// Rightmost eigenvalue (largest real part) of a by shift-and-invert about target, which must lie
/// right of the whole spectrum. deflate (may be nullptr) is a known right eigenvector left out of
/// the search, e.g. the constant null vector of a conservative operator.
PetscErrorCode RightmostEigenvalue(Mat a, double target, Vec deflate, double *lambda,
                                   double *imag = nullptr);

/// Eigenvalue of largest real part by Krylov-Schur on a itself (no shift), with deflate (may be
/// nullptr) left out; *converged is false when it did not converge within a few hundred restarts.
/// Finds an exterior eigenvalue well right of the rest, which shift-and-invert about a target
/// near the continuum's bound would miss.
PetscErrorCode LargestRealEigenvalue(Mat a, Vec deflate, double *lambda, double *imag,
                                     bool *converged);

/// The nev eigenvalues nearest zero of a W-self-adjoint, negative semi-definite Laplacian lap
/// (W lap symmetric, weights W > 0), in decreasing order (0 first), from the symmetric
/// W^1/2 lap W^-1/2 by shift-and-invert about a small positive target.
PetscErrorCode SurfaceEigenvalues(Mat lap, Vec weights, PetscInt nev, std::vector<double> *eig);

} // namespace spamguv

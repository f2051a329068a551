// Spectra of the assembled operators with SLEPc: eigenpairs nearest a target (shift-and-invert)
// and extreme eigenvalues, for verification against exact spectra and for stiffness estimates.
#pragma once

#include <petscmat.h>

namespace spamguv {

/// The eigenpair of a (real spectrum expected) nearest target; v must have a's layout.
/// symmetric selects the Hermitian solver.
PetscErrorCode NearestEigenpair(Mat a, double target, bool symmetric, double *lambda, Vec v);

/// Eigenvalue of largest magnitude (real part) of a; imag (may be nullptr) gets its imaginary part.
PetscErrorCode LargestMagnitudeEigenvalue(Mat a, bool symmetric, double *lambda, double *imag = nullptr);

/// Rightmost eigenvalue (largest real part) of a by shift-and-invert about target, which must lie
/// right of the whole spectrum. deflate (may be nullptr) is a known right eigenvector left out of
/// the search, e.g. the constant null vector of a conservative operator.
PetscErrorCode RightmostEigenvalue(Mat a, double target, Vec deflate, double *lambda, double *imag = nullptr);

} // namespace spamguv

#include "spamguv/spectrum.hpp"

#include <slepceps.h>

namespace spamguv {

// Shift-and-invert about target with an exact (LU, MUMPS in parallel) inner solve: the first
// eigenpair in the order `which`, with deflate (may be nullptr) left out of the search.
static PetscErrorCode ShiftInvert(Mat a, double target, EPSWhich which, bool symmetric, Vec deflate, double tol, PetscInt maxit,
                                  PetscScalar *kr, PetscScalar *ki, Vec v) {
  EPS eps;
  ST st;
  KSP ksp;
  PC pc;
  PetscInt nconv;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)a), &size));
  PetscCall(EPSCreate(PetscObjectComm((PetscObject)a), &eps));
  PetscCall(EPSSetOperators(eps, a, nullptr));
  PetscCall(EPSSetProblemType(eps, symmetric ? EPS_HEP : EPS_NHEP));
  if (deflate) PetscCall(EPSSetDeflationSpace(eps, 1, &deflate));
  PetscCall(EPSSetTarget(eps, target));
  PetscCall(EPSSetWhichEigenpairs(eps, which));
  PetscCall(EPSSetDimensions(eps, 1, PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(EPSSetTolerances(eps, tol, maxit));
  PetscCall(EPSGetST(eps, &st));
  PetscCall(STSetType(st, STSINVERT));
  PetscCall(STGetKSP(st, &ksp));
  PetscCall(KSPSetType(ksp, KSPPREONLY));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCLU));
  if (size > 1) PetscCall(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  PetscCall(EPSSetOptionsPrefix(eps, "spectrum_"));
  PetscCall(EPSSetFromOptions(eps));
  PetscCall(EPSSolve(eps));
  PetscCall(EPSGetConverged(eps, &nconv));
  PetscCheck(nconv > 0, PetscObjectComm((PetscObject)a), PETSC_ERR_NOT_CONVERGED, "No eigenpair converged near %g", target);
  PetscCall(EPSGetEigenpair(eps, 0, kr, ki, v, nullptr));
  PetscCall(EPSDestroy(&eps));
  PetscFunctionReturn(0);
}

PetscErrorCode NearestEigenpair(Mat a, double target, bool symmetric, double *lambda, Vec v) {
  PetscScalar kr, ki;
  PetscFunctionBeginUser;
  PetscCall(ShiftInvert(a, target, EPS_TARGET_MAGNITUDE, symmetric, nullptr, 1e-12, 500, &kr, &ki, v));
  *lambda = PetscRealPart(kr);
  PetscFunctionReturn(0);
}

PetscErrorCode RightmostEigenvalue(Mat a, double target, Vec deflate, double *lambda, double *imag) {
  PetscScalar kr, ki;
  PetscFunctionBeginUser;
  PetscCall(ShiftInvert(a, target, EPS_TARGET_REAL, false, deflate, 1e-10, 1000, &kr, &ki, nullptr));
  PetscCheck(PetscRealPart(kr) < target, PetscObjectComm((PetscObject)a), PETSC_ERR_ARG_OUTOFRANGE,
             "An eigenvalue %g lies right of the target %g: the target must bound the spectrum", (double)PetscRealPart(kr), target);
  *lambda = PetscRealPart(kr);
  if (imag) *imag = PetscRealPart(ki);
  PetscFunctionReturn(0);
}

static PetscErrorCode ExtremeEigenvalue(Mat a, bool symmetric, EPSWhich which, double *lambda, double *imag) {
  EPS eps;
  PetscInt nconv;
  PetscScalar kr, ki;
  PetscFunctionBeginUser;
  PetscCall(EPSCreate(PetscObjectComm((PetscObject)a), &eps));
  PetscCall(EPSSetOperators(eps, a, nullptr));
  PetscCall(EPSSetProblemType(eps, symmetric ? EPS_HEP : EPS_NHEP));
  PetscCall(EPSSetWhichEigenpairs(eps, which));
  PetscCall(EPSSetDimensions(eps, 1, PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(EPSSetTolerances(eps, 1e-8, 2000));
  PetscCall(EPSSetOptionsPrefix(eps, "spectrum_"));
  PetscCall(EPSSetFromOptions(eps));
  PetscCall(EPSSolve(eps));
  PetscCall(EPSGetConverged(eps, &nconv));
  PetscCheck(nconv > 0, PetscObjectComm((PetscObject)a), PETSC_ERR_NOT_CONVERGED, "Extreme eigenvalue did not converge");
  PetscCall(EPSGetEigenpair(eps, 0, &kr, &ki, nullptr, nullptr));
  *lambda = PetscRealPart(kr);
  if (imag) *imag = PetscRealPart(ki);
  PetscCall(EPSDestroy(&eps));
  PetscFunctionReturn(0);
}

PetscErrorCode LargestMagnitudeEigenvalue(Mat a, bool symmetric, double *lambda, double *imag) {
  return ExtremeEigenvalue(a, symmetric, EPS_LARGEST_MAGNITUDE, lambda, imag);
}

} // namespace spamguv

#include "spamguv/spectrum.hpp"

#include <slepceps.h>

namespace spamguv {

PetscErrorCode NearestEigenpair(Mat a, double target, bool symmetric, double *lambda, Vec v) {
  EPS eps;
  ST st;
  KSP ksp;
  PC pc;
  PetscInt nconv;
  PetscScalar kr, ki;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)a), &size));
  PetscCall(EPSCreate(PetscObjectComm((PetscObject)a), &eps));
  PetscCall(EPSSetOperators(eps, a, nullptr));
  PetscCall(EPSSetProblemType(eps, symmetric ? EPS_HEP : EPS_NHEP));
  PetscCall(EPSSetTarget(eps, target));
  PetscCall(EPSSetWhichEigenpairs(eps, EPS_TARGET_MAGNITUDE));
  PetscCall(EPSSetDimensions(eps, 1, PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(EPSSetTolerances(eps, 1e-12, 500));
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
  PetscCall(EPSGetEigenpair(eps, 0, &kr, &ki, v, nullptr));
  *lambda = PetscRealPart(kr);
  PetscCall(EPSDestroy(&eps));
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

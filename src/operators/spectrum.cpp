#include "spamguv/operators/spectrum.hpp"

#include <slepceps.h>

#include <algorithm>

namespace spamguv {

// An EPS that finds nev eigenpairs in the order `which` by shift-and-invert about target, with an
// exact (LU, MUMPS in parallel) inner solve; -spectrum_* options apply.
static PetscErrorCode ShiftInvertSolver(Mat a, double target, EPSWhich which, bool symmetric,
                                        PetscInt nev, double tol, PetscInt maxit, EPS *eps) {
  ST st;
  KSP ksp;
  PC pc;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)a), &size));
  PetscCall(EPSCreate(PetscObjectComm((PetscObject)a), eps));
  PetscCall(EPSSetOperators(*eps, a, nullptr));
  PetscCall(EPSSetProblemType(*eps, symmetric ? EPS_HEP : EPS_NHEP));
  PetscCall(EPSSetTarget(*eps, target));
  PetscCall(EPSSetWhichEigenpairs(*eps, which));
  PetscCall(EPSSetDimensions(*eps, nev, PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(EPSSetTolerances(*eps, tol, maxit));
  PetscCall(EPSGetST(*eps, &st));
  PetscCall(STSetType(st, STSINVERT));
  PetscCall(STGetKSP(st, &ksp));
  PetscCall(KSPSetType(ksp, KSPPREONLY));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCLU));
  if (size > 1) PetscCall(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  PetscCall(EPSSetOptionsPrefix(*eps, "spectrum_"));
  PetscFunctionReturn(0);
}

// The first eigenpair in the order `which` about target, with deflate (may be nullptr) left out
// of the search.
static PetscErrorCode ShiftInvert(Mat a, double target, EPSWhich which, bool symmetric, Vec deflate,
                                  double tol, PetscInt maxit, PetscScalar *kr, PetscScalar *ki,
                                  Vec v) {
  EPS eps;
  PetscInt nconv;
  PetscFunctionBeginUser;
  PetscCall(ShiftInvertSolver(a, target, which, symmetric, 1, tol, maxit, &eps));
  if (deflate) PetscCall(EPSSetDeflationSpace(eps, 1, &deflate));
  PetscCall(EPSSetFromOptions(eps));
  PetscCall(EPSSolve(eps));
  PetscCall(EPSGetConverged(eps, &nconv));
  PetscCheck(nconv > 0, PetscObjectComm((PetscObject)a), PETSC_ERR_NOT_CONVERGED,
             "No eigenpair converged near %g", target);
  PetscCall(EPSGetEigenpair(eps, 0, kr, ki, v, nullptr));
  PetscCall(EPSDestroy(&eps));
  PetscFunctionReturn(0);
}

PetscErrorCode NearestEigenpair(Mat a, double target, bool symmetric, double *lambda, Vec v) {
  PetscScalar kr, ki;
  PetscFunctionBeginUser;
  PetscCall(
      ShiftInvert(a, target, EPS_TARGET_MAGNITUDE, symmetric, nullptr, 1e-12, 500, &kr, &ki, v));
  *lambda = PetscRealPart(kr);
  PetscFunctionReturn(0);
}

PetscErrorCode RightmostEigenvalue(Mat a, double target, Vec deflate, double *lambda,
                                   double *imag) {
  PetscScalar kr, ki;
  PetscFunctionBeginUser;
  PetscCall(
      ShiftInvert(a, target, EPS_TARGET_REAL, false, deflate, 1e-10, 1000, &kr, &ki, nullptr));
  PetscCheck(PetscRealPart(kr) < target, PetscObjectComm((PetscObject)a), PETSC_ERR_ARG_OUTOFRANGE,
             "An eigenvalue %g lies right of the target %g: the target must bound the spectrum",
             (double)PetscRealPart(kr), target);
  *lambda = PetscRealPart(kr);
  if (imag) *imag = PetscRealPart(ki);
  PetscFunctionReturn(0);
}

static PetscErrorCode ExtremeEigenvalue(Mat a, bool symmetric, EPSWhich which, double *lambda,
                                        double *imag, Vec deflate = nullptr, double tol = 1e-8,
                                        PetscInt maxit = 2000) {
  EPS eps;
  PetscInt nconv;
  PetscScalar kr, ki;
  PetscFunctionBeginUser;
  PetscCall(EPSCreate(PetscObjectComm((PetscObject)a), &eps));
  PetscCall(EPSSetOperators(eps, a, nullptr));
  PetscCall(EPSSetProblemType(eps, symmetric ? EPS_HEP : EPS_NHEP));
  PetscCall(EPSSetWhichEigenpairs(eps, which));
  if (deflate) PetscCall(EPSSetDeflationSpace(eps, 1, &deflate));
  PetscCall(EPSSetDimensions(eps, 1, PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(EPSSetTolerances(eps, tol, maxit));
  PetscCall(EPSSetOptionsPrefix(eps, "spectrum_"));
  PetscCall(EPSSetFromOptions(eps));
  PetscCall(EPSSolve(eps));
  PetscCall(EPSGetConverged(eps, &nconv));
  if (nconv == 0) PetscCall(EPSDestroy(&eps));
  PetscCheck(nconv > 0, PetscObjectComm((PetscObject)a), PETSC_ERR_NOT_CONVERGED,
             "Extreme eigenvalue did not converge");
  PetscCall(EPSGetEigenpair(eps, 0, &kr, &ki, nullptr, nullptr));
  *lambda = PetscRealPart(kr);
  if (imag) *imag = PetscRealPart(ki);
  PetscCall(EPSDestroy(&eps));
  PetscFunctionReturn(0);
}

PetscErrorCode SurfaceEigenvalues(Mat lap, Vec weights, PetscInt nev, std::vector<double> *eig) {
  MPI_Comm comm = PetscObjectComm((PetscObject)lap);
  Mat s;
  Vec root, inv;
  EPS eps;
  PetscInt nconv;
  PetscReal norm;
  PetscFunctionBeginUser;
  PetscCall(MatDuplicate(lap, MAT_COPY_VALUES, &s));
  PetscCall(VecDuplicate(weights, &root));
  PetscCall(VecCopy(weights, root));
  PetscCall(VecSqrtAbs(root));
  PetscCall(VecDuplicate(root, &inv));
  PetscCall(VecCopy(root, inv));
  PetscCall(VecReciprocal(inv));
  PetscCall(MatDiagonalScale(s, root, inv)); // W^1/2 L W^-1/2 = W^-1/2 (W L) W^-1/2, symmetric
  PetscCall(MatNorm(s, NORM_INFINITY, &norm));
  // a target right of the spectrum, so that S - target I is regular
  PetscCall(ShiftInvertSolver(s, 1e-9 * norm, EPS_TARGET_REAL, true, nev, 1e-10, 1000, &eps));
  PetscCall(EPSSetFromOptions(eps));
  PetscCall(EPSSolve(eps));
  PetscCall(EPSGetConverged(eps, &nconv));
  PetscCheck(nconv >= nev, comm, PETSC_ERR_NOT_CONVERGED,
             "Only %" PetscInt_FMT " of %" PetscInt_FMT " eigenvalues converged", nconv, nev);
  eig->resize(nev);
  for (PetscInt k = 0; k < nev; ++k) {
    PetscScalar kr, ki;
    PetscCall(EPSGetEigenvalue(eps, k, &kr, &ki));
    (*eig)[k] = PetscRealPart(kr);
  }
  std::sort(eig->begin(), eig->end(), [](double a, double b) { return a > b; });
  PetscCall(EPSDestroy(&eps));
  PetscCall(VecDestroy(&root));
  PetscCall(VecDestroy(&inv));
  PetscCall(MatDestroy(&s));
  PetscFunctionReturn(0);
}

PetscErrorCode LargestRealEigenvalue(Mat a, Vec deflate, double *lambda, double *imag,
                                     bool *converged) {
  PetscFunctionBeginUser;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode ierr =
      ExtremeEigenvalue(a, false, EPS_LARGEST_REAL, lambda, imag, deflate, 1e-6, 300);
  PetscPopErrorHandler();
  *converged = ierr == 0;
  if (ierr != PETSC_ERR_NOT_CONVERGED) PetscCall(ierr);
  PetscFunctionReturn(0);
}

PetscErrorCode LargestMagnitudeEigenvalue(Mat a, bool symmetric, double *lambda, double *imag) {
  return ExtremeEigenvalue(a, symmetric, EPS_LARGEST_MAGNITUDE, lambda, imag);
}

} // namespace spamguv

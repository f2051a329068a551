// The IMEX formulation's matrices (docs/theory.md 7.3): the implicit part K of either splitting,
// its refresh at each step under the linearised split, and the explicit remainder R - K phi.
#include "spamguv/timestepping/composition.hpp"

namespace spamguv {

// The stiff linear part K of R (IMEX): CH -M* kappa L^2, LG Gamma* kappa L.
// The implicit part of the IMEX splitting: the equation's linearisation with V*'' replaced by the
// constant S, CH M* L (S - kappa L), LG -Gamma* (S - kappa L). With S at least half the largest
// V*'' of the state the explicit remainder M* L (V*'(phi) - S phi) no longer limits the step
// (the stabilised semi-implicit scheme of Shen and Yang; docs/theory.md 7.3).
PetscErrorCode CompositionProblem::ScaleStiff() {
  PetscFunctionBeginUser;
  if (imex_d_) PetscCall(VecSet(imex_d_, 0.0)); // the linearised split's V*'' is added again
  imex_lap_fresh_ = false;                      // and L's values copied again
  if (params_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatScale(stiff_, -params_.mobility * fe_.kappa)); // -M* kappa L^2
    if (stab_ != 0.0)
      PetscCall(MatAXPY(stiff_, params_.mobility * stab_, lap_, SUBSET_NONZERO_PATTERN));
  } else {
    PetscCall(MatScale(stiff_, params_.gamma * fe_.kappa)); // Gamma* kappa L
    if (stab_ != 0.0) PetscCall(MatShift(stiff_, -params_.gamma * stab_));
  }
  PetscFunctionReturn(0);
}

// The linearised split: K = dR/dphi at the start of the step, CH M* L (diag(V*'') - kappa L), LG
// -Gamma* (diag(V*'') - kappa L), so that the explicit remainder R(phi) - K phi changes only with
// phi - phi_n and no longer limits the step. Any K gives the same equation (IFunction and RHS share
// it), so K is updated by the change of V*'' since its last update.
PetscErrorCode CompositionProblem::RelineariseImex(Vec phi) {
  PetscFunctionBeginUser;
  if (!imex_d_) {
    PetscCall(VecDuplicate(d2v_, &imex_d_));
    PetscCall(VecSet(imex_d_, 0.0));
  }
  PetscCall(LocalTerms(phi, d2v_, true)); // also the preconditioners' V*''
  PetscCall(VecWAXPY(work2_, -1.0, imex_d_, d2v_));
  PetscCall(VecCopy(d2v_, imex_d_));
  if (params_.dynamics == Dynamics::CahnHilliard) {
    // L is kept in the pattern of K (L^2's), so that the update is a same-pattern AXPY: a
    // subset-pattern one inserts entry by entry and cost 12% of an IMEX run
    if (!imex_lap_) {
      PetscCall(MatDuplicate(stiff_, MAT_DO_NOT_COPY_VALUES, &imex_lap_));
      PetscCall(MatDuplicate(stiff_, MAT_DO_NOT_COPY_VALUES, &imex_ld_));
      imex_lap_fresh_ = false;
    }
    if (!imex_lap_fresh_) {
      PetscCall(MatZeroEntries(imex_lap_));
      PetscCall(MatAXPY(imex_lap_, 1.0, lap_, SUBSET_NONZERO_PATTERN));
      imex_lap_fresh_ = true;
    }
    PetscCall(MatCopy(imex_lap_, imex_ld_, SAME_NONZERO_PATTERN));
    PetscCall(MatDiagonalScale(imex_ld_, nullptr, work2_));
    PetscCall(MatAXPY(stiff_, params_.mobility, imex_ld_, SAME_NONZERO_PATTERN));
  } else {
    PetscCall(VecScale(work2_, -params_.gamma));
    PetscCall(MatDiagonalSet(stiff_, work2_, ADD_VALUES));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::StiffMatrix(Mat *k) {
  PetscFunctionBeginUser;
  if (!stiff_) {
    if (params_.dynamics == Dynamics::CahnHilliard)
      PetscCall(MatMatMult(lap_, lap_, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &stiff_));
    else
      PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &stiff_));
    PetscCall(ScaleStiff());
  }
  *k = stiff_;
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ExplicitPart(Vec phi, Vec r) const {
  PetscFunctionBeginUser;
  PetscCall(RightHandSide(phi, r));
  PetscCall(MatMult(stiff_, phi, work_));
  PetscCall(VecAXPY(r, -1.0, work_));
  PetscFunctionReturn(0);
}

} // namespace spamguv

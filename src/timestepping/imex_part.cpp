// The implicit part of the IMEX formulation (imex_part.hpp; docs/theory.md 7.3).
#include "spamguv/timestepping/imex_part.hpp"

namespace spamguv {

ImexImplicitPart::~ImexImplicitPart() {
  MatDestroy(&k_);
  VecDestroy(&d_);
  MatDestroy(&lap_k_);
  MatDestroy(&ld_);
}

void ImexImplicitPart::Configure(bool conserved, double rate, double kappa, double stab) {
  conserved_ = conserved;
  rate_ = rate;
  kappa_ = kappa;
  stab_ = stab;
}

// With S at least half the largest V*'' of the state the explicit remainder M* L (V*'(phi) - S
// phi) no longer limits the step (the stabilised semi-implicit scheme of Shen and Yang).
PetscErrorCode ImexImplicitPart::Scale(Mat lap) {
  PetscFunctionBeginUser;
  if (d_) PetscCall(VecSet(d_, 0.0)); // the linearised split's V*'' is added again
  lap_fresh_ = false;                 // and L's values copied again
  if (conserved_) {
    PetscCall(MatScale(k_, -rate_ * kappa_)); // -M* kappa L^2
    if (stab_ != 0.0) PetscCall(MatAXPY(k_, rate_ * stab_, lap, SUBSET_NONZERO_PATTERN));
  } else {
    PetscCall(MatScale(k_, rate_ * kappa_)); // Gamma* kappa L
    if (stab_ != 0.0) PetscCall(MatShift(k_, -rate_ * stab_));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ImexImplicitPart::Matrix(Mat lap, Mat *k) {
  PetscFunctionBeginUser;
  if (!k_) {
    if (conserved_)
      PetscCall(MatMatMult(lap, lap, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &k_));
    else
      PetscCall(MatDuplicate(lap, MAT_COPY_VALUES, &k_));
    PetscCall(Scale(lap));
  }
  *k = k_;
  PetscFunctionReturn(0);
}

PetscErrorCode ImexImplicitPart::Refill(Mat lap) {
  PetscFunctionBeginUser;
  if (!k_) PetscFunctionReturn(0);
  if (conserved_)
    PetscCall(MatMatMult(lap, lap, MAT_REUSE_MATRIX, PETSC_DEFAULT, &k_));
  else
    PetscCall(MatCopy(lap, k_, SAME_NONZERO_PATTERN));
  PetscCall(Scale(lap));
  PetscFunctionReturn(0);
}

PetscErrorCode ImexImplicitPart::Forget() {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&k_));
  PetscCall(MatDestroy(&lap_k_));
  PetscCall(MatDestroy(&ld_));
  PetscCall(VecDestroy(&d_));
  lap_fresh_ = false;
  PetscFunctionReturn(0);
}

PetscErrorCode ImexImplicitPart::Relinearise(Mat lap, Vec d2v, Vec work) {
  PetscFunctionBeginUser;
  PetscCheck(k_, PetscObjectComm((PetscObject)lap), PETSC_ERR_ARG_WRONGSTATE,
             "The IMEX implicit part is relinearised before it is made");
  if (!d_) {
    PetscCall(VecDuplicate(d2v, &d_));
    PetscCall(VecSet(d_, 0.0));
  }
  PetscCall(VecWAXPY(work, -1.0, d_, d2v));
  PetscCall(VecCopy(d2v, d_));
  if (conserved_) {
    // L is kept in the pattern of K (L^2's), so that the update is a same-pattern AXPY: a
    // subset-pattern one inserts entry by entry and cost 12% of an IMEX run
    if (!lap_k_) {
      PetscCall(MatDuplicate(k_, MAT_DO_NOT_COPY_VALUES, &lap_k_));
      PetscCall(MatDuplicate(k_, MAT_DO_NOT_COPY_VALUES, &ld_));
      lap_fresh_ = false;
    }
    if (!lap_fresh_) {
      PetscCall(MatZeroEntries(lap_k_));
      PetscCall(MatAXPY(lap_k_, 1.0, lap, SUBSET_NONZERO_PATTERN));
      lap_fresh_ = true;
    }
    PetscCall(MatCopy(lap_k_, ld_, SAME_NONZERO_PATTERN));
    PetscCall(MatDiagonalScale(ld_, nullptr, work));
    PetscCall(MatAXPY(k_, rate_, ld_, SAME_NONZERO_PATTERN));
  } else {
    PetscCall(VecScale(work, -rate_));
    PetscCall(MatDiagonalSet(k_, work, ADD_VALUES));
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv

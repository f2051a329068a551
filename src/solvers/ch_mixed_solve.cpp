#include "spamguv/solvers/ch_mixed_solve.hpp"

#include "spamguv/core/common.hpp"

#include <vector>

namespace spamguv {

ChMixedSolve::~ChMixedSolve() {
  MatDestroy(&mixed_);
  KSPDestroy(&ksp_);
  VecDestroy(&block_x_);
  VecDestroy(&block_rhs_);
}

PetscErrorCode ChMixedSolve::SetOperators(Mat lap, Vec) {
  PetscFunctionBeginUser;
  if (lap != lap_) { // another L may have another pattern: the block system is made anew
    PetscCall(MatDestroy(&mixed_));
    PetscCall(VecDestroy(&block_x_));
    PetscCall(VecDestroy(&block_rhs_));
  }
  lap_ = lap;
  PetscFunctionReturn(0);
}

PetscErrorCode ChMixedSolve::Assemble(double shift, double mobility, double kappa, Vec d2v) {
  PetscInt rstart, rend, n;
  PetscFunctionBeginUser;
  PetscCall(MatGetOwnershipRange(lap_, &rstart, &rend));
  PetscCall(MatGetSize(lap_, &n, nullptr));
  if (!mixed_) {
    std::vector<PetscInt> dnz(2 * (rend - rstart)), onz(2 * (rend - rstart));
    for (PetscInt i = rstart; i < rend; ++i) {
      PetscInt nc;
      const PetscInt *cols;
      PetscCall(MatGetRow(lap_, i, &nc, &cols, nullptr));
      PetscInt d = 0;
      for (PetscInt k = 0; k < nc; ++k)
        d += cols[k] >= rstart && cols[k] < rend;
      dnz[2 * (i - rstart)] = d + 1; // L block plus the shift on the diagonal
      onz[2 * (i - rstart)] = nc - d;
      dnz[2 * (i - rstart) + 1] = d + 1; // B block plus the identity
      onz[2 * (i - rstart) + 1] = nc - d;
      PetscCall(MatRestoreRow(lap_, i, &nc, &cols, nullptr));
    }
    PetscCall(MatCreateAIJ(PetscObjectComm((PetscObject)lap_), 2 * (rend - rstart),
                           2 * (rend - rstart), 2 * n, 2 * n, 0, dnz.data(), 0, onz.data(),
                           &mixed_));
    PetscCall(MatCreateVecs(mixed_, &block_x_, &block_rhs_));
  }
  const PetscScalar *f2 = nullptr;
  if (d2v) PetscCall(VecGetArrayRead(d2v, &f2));
  std::vector<PetscInt> c2;
  std::vector<PetscScalar> v2;
  for (PetscInt i = rstart; i < rend; ++i) {
    PetscInt nc;
    const PetscInt *cols;
    const PetscScalar *vals;
    PetscCall(MatGetRow(lap_, i, &nc, &cols, &vals));
    c2.resize(nc + 1);
    v2.resize(nc + 1);
    const PetscInt rphi = 2 * i, rmu = 2 * i + 1;
    for (PetscInt k = 0; k < nc; ++k) {
      c2[k] = 2 * cols[k] + 1;
      v2[k] = -mobility * vals[k];
    }
    c2[nc] = rphi;
    v2[nc] = shift;
    PetscCall(MatSetValues(mixed_, 1, &rphi, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    bool diag = false;
    for (PetscInt k = 0; k < nc; ++k) {
      c2[k] = 2 * cols[k];
      v2[k] = kappa * vals[k] - (cols[k] == i && f2 ? f2[i - rstart] : 0.0); // -B
      diag |= cols[k] == i;
    }
    PetscCheck(diag, PETSC_COMM_SELF, PETSC_ERR_PLIB, "Laplacian row without a diagonal entry");
    c2[nc] = rmu;
    v2[nc] = 1.0;
    PetscCall(MatSetValues(mixed_, 1, &rmu, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    PetscCall(MatRestoreRow(lap_, i, &nc, &cols, &vals));
  }
  if (f2) PetscCall(VecRestoreArrayRead(d2v, &f2));
  PetscCall(MatAssemblyBegin(mixed_, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(mixed_, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

// LU, and in parallel LU of the whole system on every rank (at the N one rank handles in seconds
// MUMPS's parallel triangular solves cost more).
PetscErrorCode ChMixedSolve::Update(double shift, double mobility, double kappa, Vec d2v) {
  PetscFunctionBeginUser;
  PetscCheck(lap_, PETSC_COMM_SELF, PETSC_ERR_ORDER, "ChMixedSolve::Update before SetOperators");
  PetscCall(PetscLogEventBegin(kEvents.ch_factor_make, 0, 0, 0, 0));
  PetscCall(Assemble(shift, mobility, kappa, d2v));
  if (!ksp_) {
    PC pc;
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)lap_), &size));
    PetscCall(KSPCreate(PetscObjectComm((PetscObject)lap_), &ksp_));
    PetscCall(KSPSetOptionsPrefix(ksp_, "mixed_"));
    PetscCall(KSPSetType(ksp_, KSPPREONLY));
    PetscCall(KSPGetPC(ksp_, &pc));
    PetscCall(PCSetType(pc, size > 1 ? PCREDUNDANT : PCLU));
    PetscCall(KSPSetFromOptions(ksp_));
  }
  PetscCall(KSPSetOperators(ksp_, mixed_, mixed_));
  PetscCall(KSPSetUp(ksp_));
  ++factorisations_;
  PetscCall(PetscLogEventEnd(kEvents.ch_factor_make, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode ChMixedSolve::Apply(Vec x, Vec y) {
  const PetscScalar *in;
  PetscScalar *out;
  PetscInt nl;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.ch_factor_apply, 0, 0, 0, 0));
  PetscCall(VecGetLocalSize(x, &nl));
  PetscCall(VecGetArrayRead(x, &in));
  PetscCall(VecGetArray(block_rhs_, &out));
  for (PetscInt i = 0; i < nl; ++i) {
    out[2 * i] = in[i];
    out[2 * i + 1] = 0.0;
  }
  PetscCall(VecRestoreArray(block_rhs_, &out));
  PetscCall(VecRestoreArrayRead(x, &in));
  PetscCall(KSPSolve(ksp_, block_rhs_, block_x_));
  PetscCall(VecGetArrayRead(block_x_, &in));
  PetscCall(VecGetArray(y, &out));
  for (PetscInt i = 0; i < nl; ++i)
    out[i] = in[2 * i];
  PetscCall(VecRestoreArray(y, &out));
  PetscCall(VecRestoreArrayRead(block_x_, &in));
  PetscCall(PetscLogEventEnd(kEvents.ch_factor_apply, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode ChMixedSolve::View(PetscViewer viewer) const {
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(viewer,
                                   "exact CH solve through the (phi, mu) block system: factored "
                                   "%" PetscInt_FMT " times\n",
                                   factorisations_));
  PetscCall(PetscViewerASCIIPushTab(viewer));
  if (ksp_) PetscCall(KSPView(ksp_, viewer));
  PetscCall(PetscViewerASCIIPopTab(viewer));
  PetscFunctionReturn(0);
}

} // namespace spamguv

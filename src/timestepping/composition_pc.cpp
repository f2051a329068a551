// The CH Newton preconditioners behind the TS's PCSHELL: the exact (phi, mu) block solve and the
// dispatch to the factored and Hessian preconditioners (docs/theory.md 7.3).
#include "spamguv/timestepping/composition.hpp"

namespace spamguv {

// The (phi, mu) block system of a CH Newton step, rows 2i (phi) and 2i+1 (mu) of particle i:
//   shift dphi - M* L dmu = r,   dmu - B dphi = 0,
// whose Schur complement is J = shift I - M* L B: one sparse solve gives J^-1 r exactly, with
// blocks of L's stencil instead of the wider stencil of L B.
PetscErrorCode CompositionProblem::AssembleMixed() {
  PetscInt rstart, rend;
  PetscFunctionBeginUser;
  PetscCall(MatGetOwnershipRange(lap_, &rstart, &rend));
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
                           2 * (rend - rstart), 2 * n_, 2 * n_, 0, dnz.data(), 0, onz.data(),
                           &mixed_));
    PetscCall(MatCreateVecs(mixed_, &mixed_x_, &mixed_b_));
  }
  const PetscScalar *f2 = nullptr;
  PetscCall(VecGetArrayRead(d2v_, &f2)); // V*'' at the linearisation point (IMEX: S)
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
      v2[k] = -params_.mobility * vals[k];
    }
    c2[nc] = rphi;
    v2[nc] = shift_;
    PetscCall(MatSetValues(mixed_, 1, &rphi, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    bool diag = false;
    for (PetscInt k = 0; k < nc; ++k) {
      c2[k] = 2 * cols[k];
      v2[k] = fe_.kappa * vals[k] - (cols[k] == i && f2 ? f2[i - rstart] : 0.0); // -B
      diag |= cols[k] == i;
    }
    PetscCheck(diag, PETSC_COMM_SELF, PETSC_ERR_PLIB, "Laplacian row without a diagonal entry");
    c2[nc] = rmu;
    v2[nc] = 1.0;
    PetscCall(MatSetValues(mixed_, 1, &rmu, nc + 1, c2.data(), v2.data(), INSERT_VALUES));
    PetscCall(MatRestoreRow(lap_, i, &nc, &cols, &vals));
  }
  if (f2) PetscCall(VecRestoreArrayRead(d2v_, &f2));
  PetscCall(MatAssemblyBegin(mixed_, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(mixed_, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

// The CH preconditioner in use gets L and the weights (both classes make their factors anew)
PetscErrorCode CompositionProblem::SetPcOperators() {
  PetscFunctionBeginUser;
  if (params_.solver.ch_pc == ChPreconditioner::Hessian)
    PetscCall(hessian_.SetOperators(lap_, rw_));
  else
    PetscCall(factored_.SetOperators(lap_, rw_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcSetUp(PC pc) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  if (p->params_.solver.ch_pc == ChPreconditioner::Mixed) {
    PetscCall(p->AssembleMixed());
    PetscCall(p->SetUpMixedSolver(pc));
    PetscFunctionReturn(0);
  }
  if (p->params_.solver.ch_pc == ChPreconditioner::Hessian)
    PetscCall(p->hessian_.Update(p->shift_, p->params_.mobility, p->fe_.kappa, p->d2v_));
  else
    PetscCall(
        p->factored_.Update(p->shift_, p->params_.mobility, p->fe_.kappa, p->d2v_)); // IMEX: S
  PetscFunctionReturn(0);
}

// The mixed system's exact solve: LU, and in parallel LU of the whole system on every rank (at the
// N one rank handles in seconds MUMPS's parallel triangular solves cost more).
PetscErrorCode CompositionProblem::SetUpMixedSolver(PC pc) {
  PetscFunctionBeginUser;
  if (!mixed_ksp_) {
    PC ipc;
    PetscMPIInt size;
    PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)pc), &size));
    PetscCall(KSPCreate(PetscObjectComm((PetscObject)pc), &mixed_ksp_));
    PetscCall(KSPSetOptionsPrefix(mixed_ksp_, "mixed_"));
    PetscCall(KSPSetType(mixed_ksp_, KSPPREONLY));
    PetscCall(KSPGetPC(mixed_ksp_, &ipc));
    PetscCall(PCSetType(ipc, size > 1 ? PCREDUNDANT : PCLU));
    PetscCall(KSPSetFromOptions(mixed_ksp_));
  }
  PetscCall(KSPSetOperators(mixed_ksp_, mixed_, mixed_));
  PetscCall(KSPSetUp(mixed_ksp_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcApply(PC pc, Vec x, Vec y) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  if (p->params_.solver.ch_pc != ChPreconditioner::Mixed) {
    if (p->params_.solver.ch_pc == ChPreconditioner::Hessian)
      PetscCall(p->hessian_.Apply(x, y));
    else
      PetscCall(p->factored_.Apply(x, y));
    PetscFunctionReturn(0);
  }
  const PetscScalar *in;
  PetscScalar *out;
  PetscInt nl;
  PetscCall(VecGetLocalSize(x, &nl));
  PetscCall(VecGetArrayRead(x, &in));
  PetscCall(VecGetArray(p->mixed_b_, &out));
  for (PetscInt i = 0; i < nl; ++i) {
    out[2 * i] = in[i];
    out[2 * i + 1] = 0.0;
  }
  PetscCall(VecRestoreArray(p->mixed_b_, &out));
  PetscCall(VecRestoreArrayRead(x, &in));
  PetscCall(KSPSolve(p->mixed_ksp_, p->mixed_b_, p->mixed_x_));
  PetscCall(VecGetArrayRead(p->mixed_x_, &in));
  PetscCall(VecGetArray(y, &out));
  for (PetscInt i = 0; i < nl; ++i)
    out[i] = in[2 * i];
  PetscCall(VecRestoreArray(y, &out));
  PetscCall(VecRestoreArrayRead(p->mixed_x_, &in));
  PetscFunctionReturn(0);
}

} // namespace spamguv

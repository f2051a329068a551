// The CH Newton preconditioner behind the TS's PCSHELL: the one -comp_ch_pc names, made for the
// run's operators and set up for each stage's shift and V*'' (docs/theory.md 7.3).
#include "spamguv/solvers/ch_mixed_solve.hpp"
#include "spamguv/solvers/ch_preconditioner.hpp"
#include "spamguv/solvers/ch_schur_preconditioner.hpp"
#include "spamguv/timestepping/composition.hpp"

namespace spamguv {

// The CH preconditioner in use gets L and the weights (it makes its factors anew). LG and
// -comp_ch_pc assembled have no shell preconditioner, so nothing is made for them.
PetscErrorCode CompositionProblem::SetPcOperators() {
  PetscFunctionBeginUser;
  if (!ShellPc()) PetscFunctionReturn(0);
  if (!ch_pc_) {
    switch (params().solver.ch_pc) {
    case ChPreconditioner::Mixed:
      ch_pc_ = std::make_unique<ChMixedSolve>();
      break;
    case ChPreconditioner::Hessian:
      ch_pc_ = std::make_unique<ChSchurPreconditioner>(params().solver.hessian_definite,
                                                       params().solver.hessian_hierarchy,
                                                       params().solver.hessian_spectral);
      break;
    default: { // factored
      auto factored = std::make_unique<ChFactorPreconditioner>();
      factored->set_amg_above(params().solver.factor_amg_above);
      ch_pc_ = std::move(factored);
    }
    }
  }
  PetscCall(ch_pc_->SetOperators(model_.laplacian(), model_.relative_weights()));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcSetUp(PC pc) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  PetscCall(p->ch_pc_->Update(p->shift_, p->params().mobility, p->model_.free_energy().kappa,
                              p->d2v_)); // IMEX: S
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcApply(PC pc, Vec x, Vec y) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  PetscCall(p->ch_pc_->Apply(x, y));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChPcView(PC pc, PetscViewer viewer) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  PetscCall(p->ch_pc_->View(viewer));
  PetscFunctionReturn(0);
}

} // namespace spamguv

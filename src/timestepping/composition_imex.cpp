// The problem's side of the IMEX formulation (docs/theory.md 7.3): the implicit part K
// (imex_part.hpp) at the state's V*'' under the linearised split, and the explicit remainder.
#include "spamguv/timestepping/composition.hpp"

namespace spamguv {

PetscErrorCode CompositionProblem::RelineariseImex(Vec phi) {
  PetscFunctionBeginUser;
  PetscCall(model_.LocalTerms(phi, d2v_, true)); // also the preconditioners' V*''
  PetscCall(imex_.Relinearise(model_.laplacian(), d2v_, work2_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ExplicitPart(Vec phi, Vec r) const {
  PetscFunctionBeginUser;
  PetscCall(model_.RightHandSide(phi, r));
  PetscCall(MatMult(imex_.matrix(), phi, work_));
  PetscCall(VecAXPY(r, -1.0, work_));
  PetscFunctionReturn(0);
}

} // namespace spamguv

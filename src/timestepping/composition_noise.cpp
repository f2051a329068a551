// The thermal noise of the composition dynamics in the TS (docs/theory.md, "Thermal
// fluctuations"): PreStep draws the step's deviates (the increment of a unit step), and the
// implicit IFunction adds eta / dt to R, constant over the step, with eta scaled to the length of
// the attempt (a step retried after a failed solve is shorter), so that the trapezoidal rule
// (-ts_type cn) and the implicit midpoint rule (theta) give every mode of the linearised dynamics
// its exact stationary variance at any step.
#include "spamguv/timestepping/composition.hpp"

#include <cstring>

namespace spamguv {

PetscErrorCode CompositionProblem::SetUpNoise() {
  Vec areas;
  PetscFunctionBeginUser;
  Vec rw = model_.relative_weights();
  PetscCall(VecDuplicate(work_, &areas)); // W_i = W rw_i
  if (rw) {
    PetscCall(VecCopy(rw, areas));
    PetscCall(VecScale(areas, model_.weight()));
  } else {
    PetscCall(VecSet(areas, model_.weight()));
  }
  const auto seed = (std::uint64_t)params().noise.seed;
  if (params().dynamics == Dynamics::CahnHilliard)
    PetscCall(noise_.SetupConserved(model_.laplacian(), rw ? areas : nullptr, params().noise.kT,
                                    params().mobility, seed));
  else
    PetscCall(noise_.SetupLocal(areas, params().noise.kT, params().gamma,
                                params().stat == CompositionStat::Projection, seed));
  PetscCall(VecDestroy(&areas));
  if (!noise_unit_) PetscCall(VecDuplicate(work_, &noise_unit_));
  PetscCall(VecSet(noise_unit_, 0.0));
  PetscFunctionReturn(0);
}

// The increment is drawn once per step and held over it: that is the Euler-Maruyama increment for
// the one-stage implicit types. Multistage and multistep types, and an adaptor (whose error
// estimate does not see the noise), are refused.
PetscErrorCode CompositionProblem::CheckNoiseStepper(TS ts) const {
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  TSType type;
  TSAdapt adapt;
  PetscBool none;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  const bool one_stage =
      !std::strcmp(type, TSTHETA) || !std::strcmp(type, TSBEULER) || !std::strcmp(type, TSCN);
  PetscCheck(one_stage && formulation_ == Formulation::Implicit, comm, PETSC_ERR_USER_INPUT,
             "-comp_noise_kT > 0 needs -ts_type cn (the trapezoidal rule), theta or beuler "
             "with -comp_formulation implicit or auto (given -ts_type %s)",
             type);
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &none));
  PetscCheck(none, comm, PETSC_ERR_USER_INPUT,
             "-comp_noise_kT > 0 needs fixed steps: -ts_adapt_type none (with -ts_dt)");
  PetscFunctionReturn(0);
}

} // namespace spamguv

#include "spamguv/timestepping/solver_params.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/core/common.hpp"

#include <vector>

namespace spamguv {

static const std::vector<std::string> kFormulationNames = {"auto", "implicit", "imex", "explicit"};
static const std::vector<std::string> kChPreconditionerNames = {"mixed", "factored", "assembled",
                                                                "hessian"};
static const std::vector<std::string> kImexSplitNames = {"linearised", "stabilised"};
static const std::vector<std::string> kLapFormatNames = {"aij", "sell"};

const std::string &FormulationName(Formulation f) {
  return kFormulationNames[(int)f];
}

PetscErrorCode ChSolverParams::SetFromOptions(MPI_Comm comm, bool ch) {
  int pcv = (int)ch_pc, lf = sell_products ? 1 : 0;
  PetscBool clip = clip_guess ? PETSC_TRUE : PETSC_FALSE;
  PetscBool max_norm = newton_max_norm ? PETSC_TRUE : PETSC_FALSE;
  PetscBool definite = hessian_definite ? PETSC_TRUE : PETSC_FALSE;
  PetscBool hierarchy = hessian_hierarchy ? PETSC_TRUE : PETSC_FALSE;
  PetscBool spectral = hessian_spectral ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Composition solver", "spamguv");
  if (PetscOptionsObject->printhelp || ch) {
    PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_ch_pc",
                                "CH Newton preconditioner (docs/theory.md 7.3)",
                                kChPreconditionerNames, &pcv, nullptr));
    PetscCall(
        PetscOptionsReal("-ch_factor_amg_above",
                         "Factored PC: AMG instead of ILU for a factor with max s ||L|| above "
                         "this (inf: never) [-]",
                         nullptr, factor_amg_above, &factor_amg_above, nullptr));
    PetscCall(OptionsBoolChecked(PetscOptionsObject, "-ch_hessian_definite",
                                 "Hessian PC: beta bounded below so that its factors are positive "
                                 "definite (-min V''/kappa, or see -ch_hessian_spectral)",
                                 definite, &definite, nullptr));
    PetscCall(OptionsBoolChecked(PetscOptionsObject, "-ch_hessian_hierarchy",
                                 "Hessian PC: both factors by PCMG on one hierarchy of K, made "
                                 "once per operator",
                                 hierarchy, &hierarchy, nullptr));
    PetscCall(OptionsBoolChecked(PetscOptionsObject, "-ch_hessian_spectral",
                                 "Hessian PC: the definite bound on beta from lambda_min(H, W), "
                                 "not min V''",
                                 spectral, &spectral, nullptr));
  }
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_lap_format",
                              "Format of L's copy for residual and Jacobian products",
                              kLapFormatNames, &lf, nullptr));
  PetscCall(PetscOptionsReal("-comp_newton_tol",
                             "Newton stops at an update below this fraction of the TS tolerance "
                             "(0: -snes_* only) [-]",
                             nullptr, newton_tol, &newton_tol, nullptr));
  PetscCall(OptionsBoolChecked(PetscOptionsObject, "-comp_clip_guess",
                               "Clip Newton's guess to the last accepted state's range", clip,
                               &clip, nullptr));
  PetscCall(OptionsBoolChecked(PetscOptionsObject, "-comp_newton_max_norm",
                               "-comp_newton_tol in the max norm instead of the weighted RMS norm",
                               max_norm, &max_norm, nullptr));
  PetscCall(PetscOptionsReal(
      "-comp_newton_bound",
      "Bound Newton's iterates to the last range widened by this, or the physical range "
      "(<0: none) [-]",
      nullptr, newton_bound, &newton_bound, nullptr));
  PetscCall(
      PetscOptionsInt("-comp_newton_bound_its",
                      "Fail a stage after this many clipped iterates (0: at -snes_max_it) [-]",
                      nullptr, newton_bound_its, &newton_bound_its, nullptr));
  PetscOptionsEnd();
  ch_pc = (ChPreconditioner)pcv;
  sell_products = lf == 1;
  clip_guess = clip;
  newton_max_norm = max_norm;
  hessian_definite = definite;
  hessian_hierarchy = hierarchy;
  hessian_spectral = spectral;
  PetscFunctionReturn(0);
}

PetscErrorCode ChSolverParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  if (!(std::isinf(factor_amg_above) && factor_amg_above > 0)) // inf (the default): always ILU
    PetscCall(CheckRange(comm, "-ch_factor_amg_above", factor_amg_above, 0.0, INFINITY, true, true,
                         "(or inf: always ILU)"));
  PetscCall(CheckRange(comm, "-comp_newton_tol", newton_tol, 0.0, 1.0, true, true, ""));
  PetscCall(CheckRange(comm, "-comp_newton_bound", newton_bound, -INFINITY, INFINITY, false, false,
                       "(negative: unbounded)"));
  PetscCall(CheckIntRange(comm, "-comp_newton_bound_its", newton_bound_its, 0, 1000));
  PetscFunctionReturn(0);
}

PetscErrorCode StepperParams::SetFromOptions(MPI_Comm comm) {
  int f = (int)formulation, k = (int)imex_split;
  PetscBool dt_min_set = PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Composition time stepping", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_formulation",
                              "TS formulation (auto: from -ts_type)", kFormulationNames, &f,
                              nullptr));
  PetscCall(PetscOptionsReal(
      "-comp_dt_min", "Stop when a step falls below this (default 1e-12 of -ts_max_time) [us]",
      nullptr, dt_min, &dt_min, &dt_min_set));
  PetscCall(PetscOptionsReal("-comp_range_margin",
                             "Reject stages outside the wells widened by this fraction (negative: "
                             "finite check only) [-]",
                             nullptr, range_margin, &range_margin, nullptr));
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_imex_split",
                              "IMEX implicit part: linearised each step, or stabilised by S",
                              kImexSplitNames, &k, nullptr));
  PetscCall(PetscOptionsReal("-comp_imex_stab",
                             "IMEX stabilisation S in V*'' (negative: max V*'' of phi0) [-]",
                             nullptr, imex_stab, &imex_stab, nullptr));
  PetscOptionsEnd();
  if (dt_min_set)
    PetscCall(CheckRange(comm, "-comp_dt_min", dt_min, 0.0, INFINITY, true, false, "us"));
  formulation = (Formulation)f;
  imex_split = (ImexSplit)k;
  PetscFunctionReturn(0);
}

PetscErrorCode StepperParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-comp_range_margin", range_margin, -INFINITY, INFINITY, false, false,
                       "(negative: no range check)"));
  PetscCall(CheckRange(comm, "-comp_imex_stab", imex_stab, -INFINITY, INFINITY, false, false,
                       "(negative: automatic)"));
  PetscFunctionReturn(0);
}

PetscErrorCode FaultInjection::SetFromOptions(MPI_Comm comm) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Fault injection (tests)", "spamguv");
  PetscCall(PetscOptionsReal("-test_fault_nan_time",
                             "Testing: particle 0's right-hand side is NaN from this time on [us]",
                             nullptr, nan_time, &nan_time, nullptr));
  PetscOptionsEnd();
  PetscFunctionReturn(0);
}

PetscErrorCode FaultInjection::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  if (!(std::isinf(nan_time) && nan_time > 0)) // inf (the default): no fault
    PetscCall(CheckRange(comm, "-test_fault_nan_time", nan_time, 0.0, INFINITY, true, false,
                         "us (or inf: none)"));
  PetscFunctionReturn(0);
}

PetscErrorCode FaultInjection::Apply(PetscReal t, Vec r) const {
  PetscFunctionBeginUser;
  if (t >= nan_time) {
    PetscInt lo;
    PetscCall(VecGetOwnershipRange(r, &lo, nullptr));
    if (lo == 0) PetscCall(VecSetValue(r, 0, NAN, INSERT_VALUES));
    PetscCall(VecAssemblyBegin(r));
    PetscCall(VecAssemblyEnd(r));
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv

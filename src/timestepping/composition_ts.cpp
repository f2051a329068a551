// The TS of a composition problem: its type, formulation and callbacks (composition.hpp).
#include "spamguv/timestepping/composition.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/core/option_defaults.hpp"
#include "spamguv/operators/spectrum.hpp"
#include "spamguv/timestepping/ts_types.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace spamguv {

PetscErrorCode CompositionProblem::PreStep(TS ts) {
  CompositionProblem *p;
  Vec u;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &p));
  PetscCall(TSGetSolution(ts, &u));
  PetscCall(p->steps_.BeginStep(ts));
  if (p->formulation_ == Formulation::Imex &&
      p->params().stepper.imex_split == ImexSplit::Linearised)
    PetscCall(p->RelineariseImex(u));
  if (p->noise_unit_) { // this step's deviates; the IFunction scales them to the step's length
    PetscInt step;
    PetscCall(TSGetStepNumber(ts, &step));
    PetscCall(p->noise_.Increment(step, 1.0, p->noise_unit_));
    PetscReal reach;
    PetscCall(VecNorm(p->noise_unit_, NORM_INFINITY, &reach));
    p->guards_.SetNoiseReach(reach);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::PostStep(TS ts) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &p));
  PetscCall(p->steps_.EndStep(ts));
  if (p->params().dynamics == Dynamics::LandauGinzburg &&
      p->params().stat == CompositionStat::Feedback) {
    PetscReal t, t0;
    Vec u;
    double total = 0.0;
    PetscCall(TSGetTime(ts, &t));
    PetscCall(TSGetPrevTime(ts, &t0));
    PetscCall(TSGetSolution(ts, &u));
    CompositionModel &m = p->model_;
    PetscCall(m.TotalComposition(u, &total));
    m.set_alpha(m.alpha() + p->params().stat_gain * (t - t0) *
                                (total / m.total_weight() - m.stat_reference())); // Eq 41
  }
  PetscFunctionReturn(0);
}

// The domain check of a stage (StepControl::AcceptStage)
PetscErrorCode CompositionProblem::FiniteStage(TS ts, PetscReal, Vec y, PetscBool *accept) {
  CompositionProblem *p;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &p));
  PetscCall(p->steps_.AcceptStage(y, accept));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::AttachFunctions(TS ts, Vec phi) {
  TSType type;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  Mat jr;
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  KSP ksp;
  {
    SNES snes;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESGetKSP(snes, &ksp));
  }
  if (!res_) PetscCall(VecDuplicate(phi, &res_));
  if (!res2_) PetscCall(VecDuplicate(phi, &res2_));
  if (!d2v_) PetscCall(VecDuplicate(work_, &d2v_));
  switch (formulation_) {
  case Formulation::Implicit: {
    if (ShellPc()) {
      // the shell preconditioners never look at the assembled Jacobian (with L B's wider stencil)
      PetscInt nl;
      PetscCall(VecGetLocalSize(phi, &nl));
      if (!shell_) {
        PetscCall(MatCreateShell(comm, nl, nl, model_.size(), model_.size(), this, &shell_));
        PetscCall(MatShellSetOperation(shell_, MATOP_MULT, (void (*)(void))ChJacobianMult));
      }
      PetscCall(model_.LocalTerms(phi, d2v_, true));
      PetscCall(TSSetIFunction(ts, res_, IFunctionImplicit, this));
      PetscCall(TSSetIJacobian(ts, shell_, shell_, IJacobianImplicit, this));
      if (!std::strcmp(type, TSARKIMEX)) PetscCall(TSARKIMEXSetFullyImplicit(ts, PETSC_TRUE));
      break;
    }
    PetscCall(model_.Linearisation(phi, &jr));
    if (!jac_) PetscCall(MatDuplicate(jr, MAT_COPY_VALUES, &jac_));
    Mat amat = jac_;
    if (params().dynamics == Dynamics::LandauGinzburg &&
        params().stat == CompositionStat::Projection)
      PetscCall(ProjectionCorrection(jac_, &amat));
    PetscCall(TSSetIFunction(ts, res_, IFunctionImplicit, this));
    PetscCall(TSSetIJacobian(ts, amat, jac_, IJacobianImplicit, this));
    if (!std::strcmp(type, TSARKIMEX)) PetscCall(TSARKIMEXSetFullyImplicit(ts, PETSC_TRUE));
    break;
  }
  case Formulation::Imex: {
    { // the stage equation is linear: one linear solve (ksponly), to newton_tol of the TS
      // tolerance (1e-10 with fixed steps) unless -ksp_rtol is given
      const char *prefix;
      PetscBool set;
      SNES snes;
      PetscReal atol, rtol;
      PetscCall(TSGetSNES(ts, &snes));
      PetscCall(SNESSetType(snes, SNESKSPONLY));
      PetscCall(KSPGetOptionsPrefix(ksp, &prefix));
      PetscCall(PetscOptionsHasName(nullptr, prefix, "-ksp_rtol", &set));
      PetscCall(TSGetTolerances(ts, &atol, nullptr, &rtol, nullptr));
      const double tol = params().solver.newton_tol > 0
                             ? params().solver.newton_tol * std::min(atol, rtol)
                             : 1e-10;
      if (!set)
        PetscCall(KSPSetTolerances(ksp, std::max(tol, 1e-12), PETSC_DEFAULT, PETSC_DEFAULT,
                                   PETSC_DEFAULT));
    }
    double stab =
        params().stepper.imex_split == ImexSplit::Linearised ? 0.0 : params().stepper.imex_stab;
    if (stab < 0) { // the largest V*'' of the state, at least 0
      PetscReal dmax;
      PetscCall(model_.LocalTerms(phi, d2v_, true));
      PetscCall(VecMax(d2v_, nullptr, &dmax));
      stab = std::max((double)dmax, 0.0);
    }
    PetscCall(VecSet(d2v_, stab)); // the preconditioners' V*'' of the implicit part
    const bool ch = params().dynamics == Dynamics::CahnHilliard;
    imex_.Configure(ch, ch ? params().mobility : params().gamma, model_.free_energy().kappa, stab);
    Mat k;
    PetscCall(imex_.Matrix(model_.laplacian(), &k));
    if (params().stepper.imex_split == ImexSplit::Linearised) PetscCall(RelineariseImex(phi));
    if (!jac_) PetscCall(MatDuplicate(k, MAT_COPY_VALUES, &jac_));
    PetscCall(TSSetIFunction(ts, res_, IFunctionImex, this));
    PetscCall(TSSetIJacobian(ts, jac_, jac_, IJacobianImex, this));
    PetscCall(TSSetRHSFunction(ts, res2_, RHSFunctionImex, this));
    break;
  }
  case Formulation::Explicit:
    PetscCall(model_.Linearisation(phi, &jr));
    if (!jac_) PetscCall(MatDuplicate(jr, MAT_COPY_VALUES, &jac_));
    PetscCall(TSSetRHSFunction(ts, res2_, RHSFunctionFull, this));
    PetscCall(TSSetRHSJacobian(ts, jac_, jac_, RHSJacobianFull, this));
    break;
  default:
    SETERRQ(PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP, "Unknown formulation");
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::OperatorsChanged(Mat lap, Vec h, TS ts, Vec phi) {
  PetscFunctionBeginUser;
  PetscCheck(h == model_.curvature(), PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_WRONGSTATE,
             "The curvature field is refilled in place");
  const bool pattern = lap != model_.laplacian();
  PetscCall(model_.OperatorsChanged(lap));
  if (pattern) { // a new pattern: every matrix made from L is made again
    for (Mat *m : {&jac_, &lrc_})
      PetscCall(MatDestroy(m));
    PetscCall(imex_.Forget());
    PetscCall(AttachFunctions(ts, phi));
  } else {
    PetscCall(imex_.Refill(lap)); // same pattern, new values
  }
  PetscCall(ModelChanged()); // the preconditioner is made again at its next set-up
  PetscFunctionReturn(0);
}

PetscErrorCode FitTimeSpan(TS ts) {
  PetscInt n;
  const PetscReal *times;
  PetscReal t0, tmax;
  PetscBool set;
  PetscFunctionBeginUser;
  PetscCall(TSGetTimeSpan(ts, &n, &times));
  if (n == 0) PetscFunctionReturn(0);
  PetscCall(TSGetTime(ts, &t0));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_max_time", &tmax, &set));
  if (!set || tmax > times[n - 1]) tmax = times[n - 1];
  std::vector<PetscReal> kept(1, t0);
  for (PetscInt k = 0; k < n; ++k)
    if (times[k] > t0 && times[k] < tmax) kept.push_back(times[k]);
  if (tmax > t0) kept.push_back(tmax);
  if (kept.size() >= 2) PetscCall(TSSetTimeSpan(ts, (PetscInt)kept.size(), kept.data()));
  PetscCall(TSSetMaxTime(ts, tmax));
  PetscFunctionReturn(0);
}

// glle chooses its steps with an adaptor of its own (TSGLLEAdapt), and TSSetFromOptions reads
// -ts_adapt_type for both adaptors, where only none is a type of each: a -ts_adapt_type (a
// scene's basic) is set aside while a glle TS reads its options.
static PetscErrorCode SetFromOptionsGlle(TS ts, const char type[]) {
  char adapt[64];
  PetscBool set = PETSC_FALSE;
  PetscFunctionBeginUser;
  if (!std::strcmp(type, TSGLLE))
    PetscCall(
        PetscOptionsGetString(nullptr, nullptr, "-ts_adapt_type", adapt, sizeof(adapt), &set));
  if (set) {
    PetscCall(PetscPrintf(PetscObjectComm((PetscObject)ts),
                          "Note: -ts_type glle chooses its steps with its own adaptor "
                          "(TSGLLEAdapt): -ts_adapt_type %s is not used\n",
                          adapt));
    PetscCall(PetscOptionsClearValue(nullptr, "-ts_adapt_type"));
  }
  const PetscErrorCode ierr = TSSetFromOptions(ts);
  if (set) PetscCall(PetscOptionsSetValue(nullptr, "-ts_adapt_type", adapt));
  PetscCall(ierr);
  PetscFunctionReturn(0);
}

// The shell CH preconditioners are made at a stage's first Newton iteration and kept for its
// later ones (a lag beyond -snes_max_it; PETSc makes them anew at every SNESSolve): the Jacobian
// stays exact, and the iterations to t = 3000 us of PFHub 1(d) were the same to 0.1% at 15% less
// time (docs/performance.md). -snes_lag_preconditioner 1 makes them at every iteration.
static PetscErrorCode LagPreconditionerOverStage(SNES snes) {
  const char *prefix;
  PetscBool set;
  PetscInt max_it;
  PetscFunctionBeginUser;
  PetscCall(SNESGetOptionsPrefix(snes, &prefix));
  PetscCall(PetscOptionsHasName(nullptr, prefix, "-snes_lag_preconditioner", &set));
  PetscCall(SNESGetTolerances(snes, nullptr, nullptr, nullptr, &max_it, nullptr));
  if (!set) PetscCall(SNESSetLagPreconditioner(snes, std::max<PetscInt>(max_it, 1) + 1));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::ChooseFormulation(MPI_Comm comm, TSType type, TsTypeTraits *tr) {
  PetscFunctionBeginUser;
  PetscCall(ProbeTsType(type, tr));
  PetscCheck(tr->refusal.empty(), comm, PETSC_ERR_USER_INPUT, "-ts_type %s is refused: %s", type,
             tr->refusal.c_str());
  formulation_ = params().stepper.formulation;
  if (formulation_ == Formulation::Auto)
    formulation_ = !std::strcmp(type, TSARKIMEX) && tr->imex ? Formulation::Imex
                   : tr->implicit                            ? Formulation::Implicit
                                                             : Formulation::Explicit;
  const char *form = FormulationName(formulation_).c_str();
  switch (formulation_) {
  case Formulation::Implicit:
    PetscCheck(tr->implicit, comm, PETSC_ERR_USER_INPUT,
               "-ts_type %s cannot step -comp_formulation implicit (an IFunction): %s; use "
               "-comp_formulation explicit or auto",
               type, tr->implicit_failure.c_str());
    break;
  case Formulation::Imex:
    PetscCheck(tr->imex, comm, PETSC_ERR_USER_INPUT,
               "-ts_type %s cannot step -comp_formulation imex (an IFunction plus an RHSFunction): "
               "use -comp_formulation auto",
               type);
    break;
  case Formulation::Explicit:
    PetscCheck(tr->rhs, comm, PETSC_ERR_USER_INPUT,
               "-ts_type %s cannot step -comp_formulation explicit (an RHSFunction): %s; use "
               "-comp_formulation auto",
               type, tr->rhs_failure.c_str());
    break;
  default:
    break;
  }
  // the CH shell Jacobian (factored and mixed preconditioners) is matrix-free
  const bool shell = formulation_ == Formulation::Implicit && ShellPc();
  PetscCheck(!shell || tr->shell, comm, PETSC_ERR_USER_INPUT,
             "-ts_type %s needs an assembled Jacobian (%s): use -comp_ch_pc assembled with "
             "-comp_formulation %s",
             type, tr->shell_failure.c_str(), form);
  PetscBool pc_set;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-pc_type", &pc_set));
  PetscCheck(formulation_ == Formulation::Explicit || shell || tr->lu || pc_set, comm,
             PETSC_ERR_USER_INPUT,
             "-ts_type %s cannot factor its Jacobian by LU (%s): give a -ksp_type and -pc_type, "
             "e.g. -ksp_type gmres -pc_type pbjacobi",
             type, tr->lu_failure.c_str());
  PetscFunctionReturn(0);
}

// The step of -study stiffness: the limit c / |lambda_max| of the Jacobian at a uniform state in
// each well of V* (where V*'' and so |lambda_max| are largest over the states a run passes through;
// the spinodal initial state has a smaller one), one tenth inside it since |lambda_max| is a
// Krylov estimate.
static constexpr double kExplicitSafety = 0.9;

PetscErrorCode CompositionProblem::ExplicitDefaultStep(TS ts, Vec phi) {
  PetscBool set;
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-ts_dt", &set));
  if (set) PetscFunctionReturn(0);
  double c, wells[2], lam = 0.0;
  PetscCall(ExplicitStabilityBoundary(ts, &c));
  if (c <= 0) { // no bounded real stability interval below 100 (an implicit type on the RHS)
    PetscCall(PetscPrintf(
        comm,
        "Note: no explicit stability limit found for this type: the first step is the default\n"));
    PetscFunctionReturn(0);
  }
  model_.free_energy().Wells(&wells[0], &wells[1]);
  Vec u;
  PetscCall(VecDuplicate(phi, &u));
  for (double w : wells) {
    Mat j;
    double re, im;
    PetscCall(VecSet(u, w));
    PetscCall(model_.Linearisation(u, &j));
    PetscCall(LargestMagnitudeEigenvalue(j, false, &re, &im));
    lam = std::max(lam, std::hypot(re, im));
  }
  PetscCall(VecDestroy(&u));
  const double dt = kExplicitSafety * c / lam;
  PetscReal tmax, t;
  PetscCall(TSGetMaxTime(ts, &tmax));
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSSetTimeStep(ts, std::min((PetscReal)dt, tmax - t)));
  PetscCall(PetscPrintf(
      comm,
      "Explicit step without -ts_dt: %.4g us = %.2g x the stability limit c / |lambda_max| = %.4g "
      "/ %.4g 1/us (c: the "
      "scheme's real-axis bound; lambda_max: the Jacobian's at the wells phi = %g, %g)\n",
      dt, kExplicitSafety, c, lam, wells[0], wells[1]));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionProblem::CreateTS(Vec phi0, TS *ts) {
  MPI_Comm comm = PetscObjectComm((PetscObject)phi0);
  SNES snes;
  KSP ksp;
  PC pc;
  PetscMPIInt size;
  TSType type;
  TsTypeTraits traits;
  double total = 0.0;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCall(model_.TotalComposition(phi0, &total));
  model_.set_stat_reference(total / model_.total_weight());
  if (params().dynamics == Dynamics::LandauGinzburg && params().stat == CompositionStat::Feedback) {
    PetscCall(model_.ChemicalPotential(phi0, work_)); // start with d<phi>/dt = 0
    PetscScalar s;
    PetscCall(model_.WeightedSum(work_, &s));
    model_.set_alpha(-params().gamma * s / model_.total_weight());
  }
  PetscCall(TSCreate(comm, ts));
  PetscCall(TSSetApplicationContext(*ts, this));
  PetscCall(TSSetProblemType(*ts, TS_NONLINEAR));
  PetscCall(TSSetType(*ts, TSBDF));
  PetscCall(TSSetMaxTime(*ts, 700.0));
  PetscCall(TSSetTimeStep(*ts, 1e-3));
  PetscCall(TSSetExactFinalTime(*ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetMaxSNESFailures(*ts, -1));
  PetscCall(TSGetSNES(*ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPGetPC(ksp, &pc));
  PushedOptions pushed; // the CH solve's GMRES and Newton settings: options/defaults/ch-krylov.opts
  if (ShellPc()) {
    PetscCall(PushOptionDefaults(comm, "ch-krylov", nullptr, &pushed));
    PetscCall(PCSetType(pc, PCSHELL));
    PetscCall(PCShellSetContext(pc, this));
    PetscCall(PCShellSetSetUp(pc, ChPcSetUp));
    PetscCall(PCShellSetApply(pc, ChPcApply));
    PetscCall(PCShellSetView(pc, ChPcView));
    PetscCall(PCShellSetName(pc, ch_pc_->Name()));
  } else { // the LG Jacobian has the Laplacian's pattern: a direct solve is cheap
    PetscCall(KSPSetType(ksp, KSPPREONLY));
    PetscCall(PCSetType(pc, PCLU)); // the CH Jacobian is indefinite and ILU fails on it
    if (size > 1) PetscCall(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  }
  {
    char name[64] = "bdf";
    PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_type", name, sizeof(name), nullptr));
    PetscCall(ChooseFormulation(comm, name, &traits));
    PetscCall(SetFromOptionsGlle(*ts, name));
    PetscCall(PopOptionDefaults(&pushed));
    if (ShellPc()) PetscCall(LagPreconditionerOverStage(snes));
    // The IMEX split's default tableau is ARK2c, not PETSc's ARK3: two implicit stages instead of
    // three, 13 rejected steps instead of 17 on smooth-static-ch at 1e-3 and a smaller error
    // (docs/studies.md, work-precision); -ts_arkimex_type picks another
    PetscBool subtype = PETSC_FALSE;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, "-ts_arkimex_type", &subtype));
    if (formulation_ == Formulation::Imex && !std::strcmp(name, TSARKIMEX) && !subtype)
      PetscCall(TSARKIMEXSetType(*ts, TSARKIMEX2C));
  }
  PetscCall(FitTimeSpan(*ts));
  {
    PetscReal tmax, dt, atol, rtol;
    PetscCall(TSGetMaxTime(*ts, &tmax));
    PetscCall(TSGetTimeStep(*ts, &dt));
    PetscCall(TSGetTolerances(*ts, &atol, nullptr, &rtol, nullptr));
    PetscCall(CheckRange(comm, "-ts_max_time", tmax, 0.0, INFINITY, false, false, "us"));
    PetscCall(CheckRange(comm, "-ts_dt", dt, 0.0, tmax, false, true, "us (up to -ts_max_time)"));
    PetscCall(CheckRange(comm, "-ts_atol", atol, 0.0, INFINITY, false, false, ""));
    PetscCall(CheckRange(comm, "-ts_rtol", rtol, 0.0, INFINITY, true, false, ""));
  }
  PetscCall(TSGetType(*ts, &type));
  {
    TSAdapt adapt;
    TSAdaptType atype;
    std::string failure;
    PetscCall(TSGetAdapt(*ts, &adapt));
    PetscCall(TSAdaptGetType(adapt, &atype));
    if (std::strcmp(atype, TSADAPTNONE) && std::strcmp(type, TSGLLE))
      PetscCall(ProbeAdaptivity(*ts, formulation_ == Formulation::Explicit, &failure));
    PetscCheck(
        failure.empty(), comm, PETSC_ERR_USER_INPUT,
        "-ts_type %s gives -ts_adapt_type %s no error estimate (%s): use -ts_adapt_type none "
        "(fixed steps of -ts_dt; without it an explicit type steps at its stability limit)",
        type, atype, failure.c_str());
  }
  {
    PetscReal tmax;
    PetscCall(TSGetMaxTime(*ts, &tmax));
    const double floor = params().stepper.dt_min >= 0 ? params().stepper.dt_min : 1e-12 * tmax;
    PetscCall(steps_.Attach(floor, params().stepper.range_margin >= 0,
                            formulation_ == Formulation::Explicit || traits.solves_states,
                            FormulationName(formulation_)));
    if (floor > 0) PetscCall(TSSetPreStage(*ts, PreStage));
  }
  if (params().stepper.range_margin >= 0) {
    double r0, r1;
    PetscReal lo, hi;
    model_.PhysicalRange(&r0, &r1);
    PetscCall(VecRange(phi0, &lo, &hi));
    PetscCheck(lo >= r0 && hi <= r1, comm, PETSC_ERR_USER_INPUT,
               "The initial phi, in [%g, %g], leaves the physical range [%g, %g] of "
               "-comp_range_margin %g: "
               "give a larger margin, or -comp_range_margin -1 for no range check",
               (double)lo, (double)hi, r0, r1, params().stepper.range_margin);
  }
  PetscCall(AttachFunctions(*ts, phi0));
  if (params().noise.on()) PetscCall(CheckNoiseStepper(*ts));
  if (formulation_ == Formulation::Explicit) PetscCall(ExplicitDefaultStep(*ts, phi0));
  if (formulation_ != Formulation::Explicit)
    PetscCall(guards_.Attach(*ts, params().solver, traits.solves_states));
  PetscCall(TSSetPreStep(*ts, PreStep));
  PetscCall(TSSetPostStep(*ts, PostStep));
  PetscCall(TSSetFunctionDomainError(*ts, FiniteStage));
  PetscFunctionReturn(0);
}
} // namespace spamguv

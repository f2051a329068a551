#include "spamguv/timestepping/ts_types.hpp"

#include <cmath>
#include <cstring>
#include <map>

namespace spamguv {

PetscErrorCode RegisteredTsTypes(std::vector<std::string> *types) {
  const char **names = nullptr;
  int n = 0;
  PetscFunctionBeginUser;
  PetscCall(TSInitializePackage());
  PetscCall(PetscFunctionListGet(TSList, &names, &n));
  types->clear();
  for (int k = 0; k < n; ++k) // PETSc 3.18 counts one entry past the list's end (a null name)
    if (names[k]) types->push_back(names[k]);
  PetscCall(PetscFree(names));
  PetscFunctionReturn(0);
}

namespace {

// The probe: u' = (li + le) u, u(0) = 1, with li u in the IFunction and le u in the RHS.
struct Probe {
  double li = 0.0, le = 0.0, shift = 0.0;
  double first_iterate = NAN; ///< Newton's first unknown (near 1 when it is a state of u)
  PetscInt snes_size = 0;
  PetscInt steps = 0;
  double tol = 1e-2; ///< rtol = atol of an adaptive probe
  TSConvergedReason reason = TS_CONVERGED_ITERATING;
};

PetscErrorCode ProbeIFunction(TS, PetscReal, Vec u, Vec udot, Vec f, void *ctx) {
  auto *p = static_cast<Probe *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(VecWAXPY(f, -p->li, u, udot));
  PetscFunctionReturn(0);
}

PetscErrorCode ProbeIJacobian(TS, PetscReal, Vec, Vec, PetscReal shift, Mat a, Mat pm, void *ctx) {
  auto *p = static_cast<Probe *>(ctx);
  PetscFunctionBeginUser;
  p->shift = shift;
  for (Mat m : {a, pm}) {
    PetscBool shell;
    PetscCall(PetscObjectTypeCompare((PetscObject)m, MATSHELL, &shell));
    if (shell) continue;
    PetscCall(MatSetValue(m, 0, 0, shift - p->li, INSERT_VALUES));
    PetscCall(MatAssemblyBegin(m, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(m, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ProbeRHS(TS, PetscReal, Vec u, Vec g, void *ctx) {
  PetscFunctionBeginUser;
  PetscCall(VecAXPBY(g, static_cast<Probe *>(ctx)->le, 0.0, u));
  PetscFunctionReturn(0);
}

PetscErrorCode ProbeRHSJacobian(TS, PetscReal, Vec, Mat a, Mat pm, void *ctx) {
  PetscFunctionBeginUser;
  for (Mat m : {a, pm}) {
    PetscCall(MatSetValue(m, 0, 0, static_cast<Probe *>(ctx)->le, INSERT_VALUES));
    PetscCall(MatAssemblyBegin(m, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(m, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ShellMult(Mat a, Vec x, Vec y) {
  Probe *p;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(a, &p));
  PetscCall(VecAXPBY(y, p->shift - p->li, 0.0, x));
  PetscFunctionReturn(0);
}

PetscErrorCode ShellPc(PC pc, Vec x, Vec y) {
  Probe *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  PetscCall(VecAXPBY(y, 1.0 / (p->shift - p->li), 0.0, x));
  PetscFunctionReturn(0);
}

PetscErrorCode RecordIterate(SNES snes, PetscInt it) {
  Probe *p;
  Vec x;
  PetscFunctionBeginUser;
  if (it != 0) PetscFunctionReturn(0);
  PetscCall(SNESGetApplicationContext(snes, &p));
  PetscCall(SNESGetSolution(snes, &x));
  PetscCall(VecGetSize(x, &p->snes_size));
  if (p->snes_size == 1) {
    PetscScalar v;
    PetscInt i = 0;
    PetscCall(VecGetValues(x, 1, &i, &v));
    p->first_iterate = PetscRealPart(v);
  }
  PetscFunctionReturn(0);
}

enum class Form { Implicit, Shell, Lu, Rhs, Imex };

// The subtypes of the types that have tableaux, so that a probe steps the same tableau as the run.
PetscErrorCode CopySubtype(TS from, TS to) {
  TSType type;
  PetscBool match;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(from, &type));
  PetscCall(PetscStrcmp(type, TSRK, &match));
  if (match) {
    TSRKType sub;
    PetscCall(TSRKGetType(from, &sub));
    PetscCall(TSRKSetType(to, sub));
  }
  PetscCall(PetscStrcmp(type, TSSSP, &match));
  if (match) {
    TSSSPType sub;
    PetscInt stages;
    PetscCall(TSSSPGetType(from, &sub));
    PetscCall(TSSSPSetType(to, sub));
    PetscCall(TSSSPGetNumStages(from, &stages));
    PetscCall(TSSSPSetNumStages(to, stages));
  }
  PetscCall(PetscStrcmp(type, TSGLEE, &match));
  if (match) {
    TSGLEEType sub;
    PetscCall(TSGLEEGetType(from, &sub));
    PetscCall(TSGLEESetType(to, sub));
  }
  PetscCall(PetscStrcmp(type, TSROSW, &match));
  if (match) {
    TSRosWType sub;
    PetscCall(TSRosWGetType(from, &sub));
    PetscCall(TSRosWSetType(to, sub));
  }
  PetscCall(PetscStrcmp(type, TSARKIMEX, &match));
  if (match) {
    TSARKIMEXType sub;
    PetscCall(TSARKIMEXGetType(from, &sub));
    PetscCall(TSARKIMEXSetType(to, sub));
  }
  PetscFunctionReturn(0);
}

// Steps the probe with fixed steps dt to t_end; *u is the end state, *t the end time. Errors of
// the type are returned, not raised (the caller has pushed PetscReturnErrorHandler).
PetscErrorCode StepProbe(const char *type, TS like, Form form, bool adaptive, double lambda,
                         double dt, double t_end, Probe *p, double *u, double *t) {
  TS ts = nullptr;
  Vec x = nullptr;
  Mat j = nullptr;
  PetscFunctionBeginUser;
  p->li = form == Form::Rhs ? 0.0 : form == Form::Imex ? 0.5 * lambda : lambda;
  p->le = lambda - p->li;
  PetscCall(TSCreate(PETSC_COMM_SELF, &ts));
  PetscCall(TSSetOptionsPrefix(ts, "spamguv_probe_")); // nothing of the run's -ts_* reaches it
  PetscCall(TSSetType(ts, type));
  if (like) PetscCall(CopySubtype(like, ts));
  PetscCall(TSSetProblemType(ts, TS_NONLINEAR));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, 1, &x));
  PetscCall(VecSet(x, 1.0));
  if (form == Form::Shell) {
    PetscCall(MatCreateShell(PETSC_COMM_SELF, 1, 1, 1, 1, p, &j));
    PetscCall(MatShellSetOperation(j, MATOP_MULT, (void (*)(void))ShellMult));
  } else
    PetscCall(MatCreateSeqAIJ(PETSC_COMM_SELF, 1, 1, 1, nullptr, &j));
  if (form != Form::Rhs) {
    PetscCall(TSSetIFunction(ts, nullptr, ProbeIFunction, p));
    PetscCall(TSSetIJacobian(ts, j, j, ProbeIJacobian, p));
  }
  if (form == Form::Rhs || form == Form::Imex) {
    PetscCall(TSSetRHSFunction(ts, nullptr, ProbeRHS, p));
    if (form == Form::Rhs) PetscCall(TSSetRHSJacobian(ts, j, j, ProbeRHSJacobian, p));
  }
  {
    SNES snes;
    KSP ksp;
    PC pc;
    TSAdapt adapt;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESSetApplicationContext(snes, p));
    PetscCall(SNESSetUpdate(snes, RecordIterate));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(KSPGetPC(ksp, &pc));
    if (form == Form::Shell) {
      PetscCall(KSPSetType(ksp, KSPGMRES));
      PetscCall(PCSetType(pc, PCSHELL));
      PetscCall(PCShellSetContext(pc, p));
      PetscCall(PCShellSetApply(pc, ShellPc));
    } else if (form == Form::Lu) {
      PetscCall(KSPSetType(ksp, KSPPREONLY));
      PetscCall(PCSetType(pc, PCLU));
    } else { // no factorisation: irk's Kronecker-product Jacobian (MATKAIJ) has none
      PetscCall(KSPSetType(ksp, KSPGMRES));
      PetscCall(PCSetType(pc, PCNONE));
    }
    PetscCall(TSGetAdapt(ts, &adapt));
    PetscCall(TSAdaptSetType(adapt, adaptive ? TSADAPTBASIC : TSADAPTNONE));
    if (adaptive) PetscCall(TSSetTolerances(ts, p->tol, nullptr, p->tol, nullptr));
  }
  // the type's defaults (glle sets up its schemes and acceptance test here); the prefix keeps the
  // run's options out
  PetscCall(TSSetFromOptions(ts));
  PetscCall(TSSetTimeStep(ts, dt));
  PetscCall(TSSetMaxTime(ts, t_end));
  PetscCall(TSSetMaxSteps(ts, 100000));
  PetscCall(TSSetMaxSNESFailures(ts, -1));
  PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscErrorCode ierr = TSSolve(ts, x);
  if (!ierr) {
    PetscReal tt;
    PetscScalar v;
    PetscInt i = 0;
    PetscCall(TSGetStepNumber(ts, &p->steps));
    PetscCall(TSGetConvergedReason(ts, &p->reason));
    PetscCall(TSGetTime(ts, &tt));
    PetscCall(VecGetValues(x, 1, &i, &v));
    *t = tt;
    *u = PetscRealPart(v);
  }
  TSDestroy(&ts);
  VecDestroy(&x);
  MatDestroy(&j);
  PetscFunctionReturn(ierr);
}

// One formulation of the probe: "" when it gives u(0.1) of u' = -u to first order in dt = 0.01,
// else why not.
std::string ProbeForm(const char *type, Form form, Probe *p, bool adaptive = false,
                      TS like = nullptr) {
  // adaptive: u' = -10 u to t = 1 from a first step of 0.1, where every scheme's error estimate
  // is far above 1e-6, so that the tolerance decides the steps
  const double lambda = adaptive ? -10.0 : -1.0, t_end = adaptive ? 1.0 : 0.1,
               dt = adaptive ? 0.1 : 0.01;
  const double exact = std::exp(lambda * t_end), accuracy = adaptive ? 1e-2 : 2e-3;
  double u = NAN, t = NAN;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode ierr = StepProbe(type, like, form, adaptive, lambda, dt, t_end, p, &u, &t);
  PetscPopErrorHandler();
  char buf[256];
  if (ierr) {
    const char *text = nullptr;
    char *specific = nullptr;
    PetscErrorMessage(ierr, &text, &specific);
    std::snprintf(buf, sizeof(buf), "%s",
                  specific && *specific ? specific
                  : text                ? text
                                        : "PETSc error");
  } else if (std::abs(t - t_end) > 1e-9)
    std::snprintf(
        buf, sizeof(buf),
        "it does not keep to the given steps and end time (ended at t = %.4g, not %.4g, %s)", t,
        t_end, TSConvergedReasons[p->reason]);
  else if (u == 1.0)
    std::snprintf(
        buf, sizeof(buf),
        "it left the state unchanged (it calls a function this formulation does not set)");
  else if (!(std::abs(u - exact) < accuracy))
    std::snprintf(buf, sizeof(buf), "u(%.2g) = %.6g, not %.6g", t_end, u, exact);
  else
    return "";
  return buf;
}

} // namespace

PetscErrorCode ProbeTsType(const std::string &type, TsTypeTraits *traits) {
  static std::map<std::string, TsTypeTraits> cache;
  // registered for other problem forms; stepped on a first-order IFunction or RHSFunction alone
  // they dereference what is not set (PETSc 3.18)
  static const std::map<std::string, std::string> other_forms = {
      {TSALPHA2, "a scheme for second-order systems u'' = f(t, u, u') (TSSetI2Function)"},
      {TSMIMEX, "a scheme for a DMPlex discretisation with a PetscDS"},
      {TSDISCGRAD,
       "a scheme for a discrete-gradient formulation of the energy (TSDiscGradSetFormulation)"}};
  PetscFunctionBeginUser;
  const auto hit = cache.find(type);
  if (hit != cache.end()) {
    *traits = hit->second;
    PetscFunctionReturn(0);
  }
  TsTypeTraits r;
  r.type = type;
  const auto other = other_forms.find(type);
  if (other != other_forms.end())
    r.refusal = other->second;
  else {
    Probe p;
    r.implicit_failure = ProbeForm(type.c_str(), Form::Implicit, &p);
    r.implicit = r.implicit_failure.empty();
    r.solves_states = r.implicit && p.snes_size == 1 && std::abs(p.first_iterate - 1.0) < 0.1;
    if (r.implicit) {
      r.shell_failure = ProbeForm(type.c_str(), Form::Shell, &p);
      r.shell = r.shell_failure.empty();
      r.lu_failure = ProbeForm(type.c_str(), Form::Lu, &p);
      r.lu = r.lu_failure.empty();
      r.imex = ProbeForm(type.c_str(), Form::Imex, &p).empty();
    }
    r.rhs_failure = ProbeForm(type.c_str(), Form::Rhs, &p);
    r.rhs = r.rhs_failure.empty();
    if (!r.implicit && !r.rhs)
      r.refusal =
          "with an IFunction: " + r.implicit_failure + "; with an RHSFunction: " + r.rhs_failure;
  }
  cache[type] = r;
  *traits = r;
  PetscFunctionReturn(0);
}

PetscErrorCode ProbeAdaptivity(TS ts, bool rhs, std::string *failure) {
  TSType type;
  Probe p;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  *failure = ProbeForm(type, rhs ? Form::Rhs : Form::Implicit, &p, true, ts);
  // a type with an estimate takes other steps at a tighter tolerance; one without keeps the given
  // dt, and TSAdaptBasic then accepts every step whatever -ts_rtol says
  if (failure->empty()) {
    const PetscInt loose = p.steps;
    p.tol = 1e-6;
    const std::string tight = ProbeForm(type, rhs ? Form::Rhs : Form::Implicit, &p, true, ts);
    if (tight.empty() && p.steps == loose)
      *failure = "it has no error estimate: every step is accepted at the given dt, whatever "
                 "-ts_rtol and -ts_atol say";
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ExplicitStabilityBoundary(TS ts, double *c) {
  TSType type;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  *c = 0.0;
  // |R(z)| of one step of size 1 on u' = -z u; the region is scanned outward from 0 and its first
  // edge bisected (the real-axis stability interval of every explicit Runge-Kutta scheme starts at
  // 0)
  auto amplification = [&](double z, double *g) -> PetscErrorCode {
    Probe p;
    double u = NAN, t;
    PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
    const PetscErrorCode ierr = StepProbe(type, ts, Form::Rhs, false, -z, 1.0, 1.0, &p, &u, &t);
    PetscPopErrorHandler();
    *g = ierr ? NAN : std::abs(u);
    return 0;
  };
  double lo = 0.0, hi = 0.0, g = 0.0;
  for (double z = 0.05; z <= 100.0; z *= 1.1) { // at most 80 probes, then 25 bisections
    PetscCall(amplification(z, &g));
    if (!(g <= 1.0 + 1e-12)) {
      hi = z;
      break;
    }
    lo = z;
  }
  if (hi == 0.0 || std::isnan(g)) PetscFunctionReturn(0);
  for (int k = 0; k < 25; ++k) {
    const double mid = 0.5 * (lo + hi);
    PetscCall(amplification(mid, &g));
    (g <= 1.0 + 1e-12 ? lo : hi) = mid;
  }
  *c = lo;
  PetscFunctionReturn(0);
}

} // namespace spamguv

#include "spamguv/studies/scheme.hpp"

#include "spamguv/timestepping/monitor.hpp"

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <map>

namespace spamguv {

// Classical orders of the PETSc 3.18 tableaux the studies use.
static int DesignOrder(const std::string &name, const std::string &sub) {
  if (name == "beuler" || name == "euler") return 1;
  if (name == "cn") return 2;
  if (name.rfind("bdf", 0) == 0) return name.size() == 4 ? name[3] - '0' : 2;
  static const std::map<std::string, int> ark = {
      {"1bee", 1},   {"a2", 2}, {"l2", 2},   {"ars122", 2}, {"2c", 2}, {"2d", 2}, {"2e", 2},
      {"prssp2", 2}, {"3", 3},  {"bpr3", 3}, {"ars443", 3}, {"4", 4},  {"5", 5}};
  static const std::map<std::string, int> rosw = {
      {"theta1", 1},     {"theta2", 2},      {"2m", 2},          {"2p", 2},
      {"ra3pw", 3},      {"ra34pw2", 3},     {"rodas3", 3},      {"sandu3", 3},
      {"assp3p3s1c", 3}, {"lassp3p4s2c", 3}, {"lllsp3p4s2c", 3}, {"ark3", 3}};
  static const std::map<std::string, int> rk = {{"1fe", 1}, {"2a", 2}, {"3", 3},   {"3bs", 3},
                                                {"4", 4},   {"5f", 5}, {"5dp", 5}, {"5bs", 5}};
  const std::map<std::string, int> *table = name == "rk"                    ? &rk
                                            : name == "rosw"                ? &rosw
                                            : name.rfind("arkimex", 0) == 0 ? &ark
                                                                            : nullptr;
  if (!table) return 0;
  const std::string s = sub.empty() ? (name == "rk"     ? "3bs"
                                       : name == "rosw" ? "ra34pw2"
                                                        : "3")
                                    : sub; // PETSc's defaults
  const auto it = table->find(s);
  return it == table->end() ? 0 : it->second;
}

static const char kKnown[] = "beuler, cn, bdf, bdf1..bdf6, arkimex[/TYPE], arkimexfi[/TYPE], "
                             "rosw[/TYPE], rk[/TYPE], euler, seed";

static PetscErrorCode SchemeOptions(MPI_Comm comm, const char opt[], const std::string &text,
                                    const std::string &name, const std::string &sub,
                                    SchemeSpec *spec) {
  PetscFunctionBeginUser;
  OptionList &o = spec->options;
  if (name == "beuler" || name == "cn" || name == "euler")
    o.push_back({"-ts_type", name});
  else if (name.rfind("bdf", 0) == 0 &&
           (name.size() == 3 || (name.size() == 4 && name[3] >= '1' && name[3] <= '6'))) {
    o.push_back({"-ts_type", "bdf"});
    if (name.size() == 4) o.push_back({"-ts_bdf_order", name.substr(3)});
  } else if (name == "arkimex" || name == "arkimexfi") {
    o.push_back({"-ts_type", "arkimex"});
    if (!sub.empty()) o.push_back({"-ts_arkimex_type", sub});
    spec->formulation = name == "arkimex" ? Formulation::Imex : Formulation::Implicit;
  } else if (name == "rosw") {
    o.push_back({"-ts_type", "rosw"});
    if (!sub.empty()) o.push_back({"-ts_rosw_type", sub});
  } else if (name == "rk") {
    o.push_back({"-ts_type", "rk"});
    if (!sub.empty()) o.push_back({"-ts_rk_type", sub});
  } else
    SETERRQ(comm, PETSC_ERR_USER_INPUT, "Option %s: unknown scheme '%s' in '%s'; known: %s", opt,
            name.c_str(), text.c_str(), kKnown);
  if (!sub.empty() && name != "arkimex" && name != "arkimexfi" && name != "rosw" && name != "rk")
    SETERRQ(comm, PETSC_ERR_USER_INPUT, "Option %s: scheme '%s' takes no /TYPE", opt, text.c_str());
  spec->design_order = DesignOrder(name, sub);
  PetscFunctionReturn(0);
}

PetscErrorCode ParseScheme(MPI_Comm comm, const char opt[], const std::string &text,
                           SchemeSpec *spec) {
  PetscFunctionBeginUser;
  *spec = SchemeSpec();
  spec->text = text;
  if (text == "seed") { // the seed paper's explicit Euler at 1e-4 us
    spec->options = {{"-ts_type", "euler"}};
    spec->fixed = true;
    spec->value = 1e-4;
    spec->family = "seed (euler@1e-4)";
    spec->design_order = 1;
  } else {
    const auto sep = text.find_first_of(":@");
    PetscCheck(sep != std::string::npos && sep > 0 && sep + 1 < text.size(), comm,
               PETSC_ERR_USER_INPUT,
               "Option %s: scheme '%s' needs NAME[/TYPE]:TOL (adaptive) or NAME[/TYPE]@DT (fixed "
               "steps), or seed",
               opt, text.c_str());
    const std::string head = text.substr(0, sep), num = text.substr(sep + 1);
    char *end = nullptr;
    spec->value = std::strtod(num.c_str(), &end);
    PetscCheck(end && *end == '\0' && spec->value > 0 && std::isfinite(spec->value), comm,
               PETSC_ERR_USER_INPUT, "Option %s: '%s' in scheme '%s' is not a positive number", opt,
               num.c_str(), text.c_str());
    spec->fixed = text[sep] == '@';
    const auto slash = head.find('/');
    const std::string name = head.substr(0, slash),
                      sub = slash == std::string::npos ? "" : head.substr(slash + 1);
    PetscCall(SchemeOptions(comm, opt, text, name, sub, spec));
    spec->family = head + (spec->fixed ? " fixed" : "");
  }
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", spec->value);
  if (spec->fixed) {
    spec->options.push_back({"-ts_adapt_type", "none"});
    if (spec->family.rfind("bdf", 0) == 0 && spec->design_order >= 3) {
      spec->startup_dt = std::min(spec->value, std::pow(spec->value, 0.5 * spec->design_order));
      std::snprintf(buf, sizeof(buf), "%.17g", spec->startup_dt);
    }
    spec->options.push_back({"-ts_dt", buf});
  } else {
    spec->options.push_back({"-ts_adapt_type", "basic"});
    spec->options.push_back({"-ts_rtol", buf});
    spec->options.push_back({"-ts_atol", buf});
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FixedStepScheme(MPI_Comm comm, const char opt[], const std::string &name, double dt,
                               SchemeSpec *spec) {
  char buf[64];
  PetscFunctionBeginUser;
  std::snprintf(buf, sizeof(buf), "@%.17g", dt);
  PetscCall(ParseScheme(comm, opt, name + buf, spec));
  PetscFunctionReturn(0);
}

PetscErrorCode RelativeDistance(Vec a, Vec b, double *d) {
  Vec w;
  PetscReal nd, nb;
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(a, &w));
  PetscCall(VecWAXPY(w, -1.0, b, a));
  PetscCall(VecNorm(w, NORM_2, &nd));
  PetscCall(VecNorm(b, NORM_2, &nb));
  *d = nb > 0 ? nd / nb : nd;
  PetscCall(VecDestroy(&w));
  PetscFunctionReturn(0);
}

// The options a run sets, and what they were before it.
struct SavedOption {
  std::string key, value;
  bool had = false;
  bool used = false; ///< it had been read before the run: it counts as used after the restore too
};

static PetscErrorCode SetRunOptions(const OptionList &opts, std::vector<SavedOption> *saved) {
  PetscFunctionBeginUser;
  for (const auto &o : opts) {
    SavedOption s;
    char buf[PETSC_MAX_PATH_LEN];
    PetscBool had;
    s.key = o.first;
    PetscCall(PetscOptionsGetString(nullptr, nullptr, o.first.c_str(), buf, sizeof(buf), &had));
    s.had = had;
    if (had) s.value = buf;
    saved->push_back(s);
    PetscCall(PetscOptionsSetValue(nullptr, o.first.c_str(),
                                   o.second.empty() ? nullptr : o.second.c_str()));
  }
  PetscFunctionReturn(0);
}

// A scene's -ts_time_span (its output times) and -ts_bdf_order are not the study's scheme's:
// cleared for the run.
static PetscErrorCode ClearRunOption(const char key[], std::vector<SavedOption> *saved) {
  char buf[PETSC_MAX_PATH_LEN];
  PetscBool had;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetString(nullptr, nullptr, key, buf, sizeof(buf), &had));
  if (!had) PetscFunctionReturn(0);
  saved->push_back({key, buf, true, true});
  PetscCall(PetscOptionsClearValue(nullptr, key));
  PetscFunctionReturn(0);
}

static PetscErrorCode RestoreRunOptions(const std::vector<SavedOption> &saved) {
  PetscFunctionBeginUser;
  for (auto it = saved.rbegin(); it != saved.rend(); ++it) {
    if (it->had)
      PetscCall(PetscOptionsSetValue(nullptr, it->key.c_str(),
                                     it->value.empty() ? nullptr : it->value.c_str()));
    else
      PetscCall(PetscOptionsClearValue(nullptr, it->key.c_str()));
    PetscBool set;
    if (it->used) PetscCall(PetscOptionsHasName(nullptr, nullptr, it->key.c_str(), &set));
  }
  PetscFunctionReturn(0);
}

// After each step of a start-up: the next step is kStartupRatio times larger, up to the fixed dt.
// Once dt is reached the monitor stops intervening, so that the TS meets the end time itself.
struct Startup {
  double dt, last;
  bool done = false;
};

static PetscErrorCode StartupMonitor(TS ts, PetscInt step, PetscReal t, Vec, void *ctx) {
  auto *st = static_cast<Startup *>(ctx);
  PetscReal tmax;
  PetscFunctionBeginUser;
  if (step == 0 || st->done) PetscFunctionReturn(0);
  PetscCall(TSGetMaxTime(ts, &tmax));
  st->last = std::min(st->dt, kStartupRatio * st->last);
  st->done = st->last == st->dt;
  PetscCall(TSSetTimeStep(ts, std::min(st->last, tmax - t)));
  PetscFunctionReturn(0);
}

PetscErrorCode RunScheme(const SchemeContext &ctx, const SchemeSpec &spec, Vec phi0, Vec phi,
                         SchemeResult *r) {
  std::vector<SavedOption> saved;
  CompositionParams comp = ctx.comp;
  TS ts = nullptr;
  PetscFunctionBeginUser;
  *r = SchemeResult();
  if (spec.formulation != Formulation::Auto) comp.stepper.formulation = spec.formulation;
  if (spec.fixed)
    comp.solver.newton_tol =
        0.0; // fixed steps: Newton to the -snes_* tolerances, not to a TS tolerance
  PetscCall(ClearRunOption("-ts_time_span", &saved));
  PetscCall(ClearRunOption("-ts_bdf_order", &saved)); // a scheme names its own order (bdf is BDF2)
  PetscCall(SetRunOptions(spec.options, &saved));
  PetscCall(VecCopy(phi0, phi));
  CompositionProblem problem;
  PetscCall(problem.Setup(*ctx.surface, ctx.lap, ctx.h, ctx.fe, comp, ctx.area));
  BlowUpState blow;
  blow.bound = ctx.blowup;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  PetscErrorCode ierr = problem.CreateTS(phi, &ts);
  if (!ierr) ierr = TSSetMaxTime(ts, ctx.t_end);
  if (!ierr) ierr = TSSetMaxSteps(ts, ctx.max_steps);
  if (!ierr) ierr = TSSetErrorIfStepFails(ts, PETSC_FALSE);
  if (!ierr) ierr = AttachBlowUpCheck(ts, &blow);
  Startup startup{spec.value, spec.startup_dt};
  if (!ierr && spec.startup_dt > 0) ierr = TSMonitorSet(ts, StartupMonitor, &startup, nullptr);
  const double t0 = MPI_Wtime();
  const std::clock_t c0 = std::clock();
  if (!ierr) ierr = TSSolve(ts, phi);
  r->wall = MPI_Wtime() - t0;
  r->cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  PetscPopErrorHandler();
  if (ts) {
    TSConvergedReason reason = TS_CONVERGED_ITERATING;
    PetscCall(TSGetTime(ts, &r->t_final));
    PetscCall(TSGetStepNumber(ts, &r->steps));
    PetscCall(TSGetStepRejections(ts, &r->rejections));
    PetscCall(TSGetSNESIterations(ts, &r->newton));
    PetscCall(TSGetKSPIterations(ts, &r->krylov));
    PetscCall(TSGetConvergedReason(ts, &reason));
    r->reason = TSConvergedReasons[reason];
    // glle leaves the reason at CONVERGED_ITERATING when it reaches the end time
    r->ok = !ierr && reason >= 0 &&
            std::abs(r->t_final - ctx.t_end) <= 1e-9 * std::max(1.0, ctx.t_end) && !blow.blown;
    if (blow.blown)
      r->reason = "blow-up (max |phi| above the bound or not finite)";
    else if (reason < 0)
      r->reason = problem.steps().StopReason(ts);
  }
  if (ts) r->formulation = FormulationName(problem.formulation());
  if (ierr) {
    const char *text = nullptr;
    char *specific = nullptr;
    PetscErrorMessage(ierr, &text, &specific);
    r->ok = false;
    r->reason =
        specific && *specific ? specific : std::string("PETSc error: ") + (text ? text : "unknown");
    // CreateTS refuses a type before its first step with a message naming -ts_type
    r->refused = ierr == PETSC_ERR_USER_INPUT && r->reason.rfind("-ts_type ", 0) == 0;
  }
  // fixed steps: a rejected stage (outside the physical range) would go on at a quarter of dt
  if (r->ok && spec.fixed && r->rejections > 0) {
    r->ok = false;
    r->reason = "a fixed step was rejected (phi outside the physical range or a failed solve)";
  }
  if (r->ok) {
    PetscReal norm;
    PetscCall(VecNorm(phi, NORM_INFINITY, &norm));
    if (PetscIsInfOrNanReal(norm)) {
      r->ok = false;
      r->reason = "non-finite phi";
    } else
      PetscCall(problem.model().Energy(phi, &r->energy));
  }
  PetscCall(TSDestroy(&ts));
  PetscCall(RestoreRunOptions(saved));
  PetscFunctionReturn(0);
}

static PetscErrorCode StableAt(const SchemeContext &base, const std::string &name, Vec phi0,
                               Vec phi, double dt, PetscInt steps, bool *stable) {
  SchemeContext ctx = base;
  SchemeSpec spec;
  SchemeResult r;
  PetscFunctionBeginUser;
  ctx.t_end = dt * steps;
  PetscCall(
      FixedStepScheme(PetscObjectComm((PetscObject)phi0), "stability limit", name, dt, &spec));
  PetscCall(RunScheme(ctx, spec, phi0, phi, &r));
  *stable = r.ok;
  PetscFunctionReturn(0);
}

PetscErrorCode ObservedStabilityLimit(SchemeContext ctx, const std::string &name, Vec phi0,
                                      double lo, double hi, PetscInt steps, int iterations,
                                      double *dt, double *width) {
  MPI_Comm comm = PetscObjectComm((PetscObject)phi0);
  Vec phi;
  bool stable;
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(phi0, &phi));
  PetscCall(StableAt(ctx, name, phi0, phi, lo, steps, &stable));
  PetscCheck(stable, comm, PETSC_ERR_NOT_CONVERGED,
             "%s is unstable already at the lower bracket dt = %g us", name.c_str(), lo);
  PetscCall(StableAt(ctx, name, phi0, phi, hi, steps, &stable));
  PetscCheck(!stable, comm, PETSC_ERR_NOT_CONVERGED,
             "%s is still stable at the upper bracket dt = %g us", name.c_str(), hi);
  for (int k = 0; k < iterations; ++k) {
    const double mid = std::sqrt(lo * hi);
    PetscCall(StableAt(ctx, name, phi0, phi, mid, steps, &stable));
    (stable ? lo : hi) = mid;
  }
  *dt = std::sqrt(lo * hi);
  *width = hi / lo - 1.0;
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

} // namespace spamguv

// Composition dynamics against exact answers: conservation for every implicit and IMEX TS type,
// free-energy decay, and linear growth rates against the CH and LG dispersion relations.
#include "composition_fixture.hpp"
#include "spamguv/operators/spectrum.hpp"
#include "spamguv/studies/study.hpp"
#include "spamguv/timestepping/monitor.hpp"
#include "test_util.hpp"

using namespace spamguv;

using DynRun = test::CompositionRun;

// Sets options for one run (cleared again by the caller).
static void SetOptions(const std::vector<std::pair<const char *, const char *>> &opts) {
  for (const auto &o : opts)
    PetscOptionsSetValue(nullptr, o.first, o.second);
}
static void ClearOptions(const std::vector<std::pair<const char *, const char *>> &opts) {
  for (const auto &o : opts)
    PetscOptionsClearValue(nullptr, o.first);
}

struct Outcome {
  double drift = 1, tf = 0;
  PetscInt increases = -1, steps = 0;
  TSConvergedReason reason = TS_CONVERGED_ITERATING;
  SNESConvergedReason snes_reason = SNES_CONVERGED_ITERATING; // of the last nonlinear solve
  PetscInt snes_its = 0;                                      // its iterations
};

// stop_on_failure: a failed step ends the solve with its reason instead of an error
static PetscErrorCode Evolve(DynRun &r,
                             const std::vector<std::pair<const char *, const char *>> &opts,
                             Outcome *o, bool stop_on_failure = false) {
  TS ts;
  MonitorParams mp;
  mp.file = "";
  mp.progress_interval = 0;
  PetscFunctionBeginUser;
  SetOptions(opts);
  PetscCall(r.problem.CreateTS(r.phi, &ts));
  CompositionMonitor mon(r.problem, mp);
  PetscCall(mon.Attach(ts, r.phi));
  if (stop_on_failure) PetscCall(TSSetErrorIfStepFails(ts, PETSC_FALSE));
  PetscCall(TSSolve(ts, r.phi));
  double total;
  PetscCall(r.problem.model().TotalComposition(r.phi, &total));
  o->drift = std::abs(total - mon.initial_total()) / mon.total_scale();
  o->increases = mon.energy_increases();
  PetscCall(TSGetTime(ts, &o->tf));
  PetscCall(TSGetStepNumber(ts, &o->steps));
  PetscCall(TSGetConvergedReason(ts, &o->reason));
  SNES snes;
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetConvergedReason(snes, &o->snes_reason));
  PetscCall(SNESGetIterationNumber(snes, &o->snes_its));
  PetscCall(TSDestroy(&ts));
  ClearOptions(opts);
  PetscFunctionReturn(0);
}

// Every implicit and IMEX type keeps sum(phi) to 1e-10 of sum |phi0| over 700 us; beuler and BDF
// with adaptive steps never raise the free energy (full Newton).
TEST(CahnHilliard, ConservesCompositionForEveryImplicitType) {
  const std::vector<std::vector<std::pair<const char *, const char *>>> types = {
      {{"-ts_type", "beuler"}},
      {{"-ts_type", "cn"}},
      {{"-ts_type", "theta"}, {"-ts_theta_theta", "0.6"}},
      {{"-ts_type", "bdf"}, {"-ts_bdf_order", "2"}},
      {{"-ts_type", "bdf"}, {"-ts_bdf_order", "4"}},
      {{"-ts_type", "arkimex"}, {"-ts_arkimex_fully_implicit", "1"}},
  };
  for (const auto &t : types) {
    DynRun r;
    test::SmallRoughVesicle(r);
    if (std::string(t[0].second) == "arkimex") r.comp.stepper.formulation = Formulation::Implicit;
    ASSERT_EQ(r.Build(), 0);
    InitialParams ip;
    ASSERT_EQ(SetInitialComposition(r.ps, ip, r.phi), 0);
    auto opts = t;
    opts.push_back({"-ts_max_time", "700"});
    opts.push_back({"-ts_adapt_type", "basic"});
    opts.push_back({"-ts_dt", "1e-3"});
    opts.push_back({"-ts_rtol", "1e-3"});
    opts.push_back({"-ts_atol", "1e-3"});
    Outcome o;
    ASSERT_EQ(Evolve(r, opts, &o), 0) << t[0].second;
    std::string name;
    for (const auto &kv : t)
      name += std::string(kv.first) + " " + kv.second + " ";
    std::printf("  %-60s steps %5d drift %.2e energy increases %d\n", name.c_str(), (int)o.steps,
                o.drift, (int)o.increases);
    std::fflush(stdout);
    EXPECT_NEAR(o.tf, 700.0, 1e-9) << name;
    EXPECT_EQ(o.reason, TS_CONVERGED_TIME) << name;
    EXPECT_LT(o.drift, 1e-10) << name;
    if (name.find("beuler") != std::string::npos || name.find("bdf") != std::string::npos) {
      EXPECT_EQ(o.increases, 0) << name;
    }
  }
}

// Rosenbrock-W (linearly implicit): at steps above ~5 us a stage of the phi^10 potential
// overflows on this small vesicle and the step cannot be rescued, so the step is capped at 2 us.
TEST(CahnHilliard, RosenbrockConserves) {
  DynRun r;
  test::SmallRoughVesicle(r);
  ASSERT_EQ(r.Build(), 0);
  InitialParams ip;
  ASSERT_EQ(SetInitialComposition(r.ps, ip, r.phi), 0);
  Outcome o;
  ASSERT_EQ(Evolve(r,
                   {{"-ts_type", "rosw"},
                    {"-ts_adapt_dt_max", "2"},
                    {"-ts_max_time", "700"},
                    {"-ts_dt", "1e-3"}},
                   &o),
            0);
  std::printf("  rosw, dt <= 2: steps %5d drift %.2e\n", (int)o.steps, o.drift);
  EXPECT_NEAR(o.tf, 700.0, 1e-9);
  EXPECT_LT(o.drift, 1e-10);
}

// The IMEX formulation at fixed steps conserves the composition to 1e-10 over 50 us, with the
// stabilised split (whose explicit part limits the step) and the linearised one. IMEX Euler (1bee)
// is run with the stabilised split only: with the linearised one it is linearly implicit Euler,
// whose (I - dt J)^-1 amplifies the seed operator's growing modes at this fixed dt (the energy
// reached 1e9 by 0.6 us; error control, which the fixed step lacks, keeps the adaptive runs right).
TEST(CahnHilliard, ImexConservesAtFixedSteps) {
  const std::vector<std::pair<ImexSplit, const char *>> cases = {{ImexSplit::Stabilised, "1bee"},
                                                                 {ImexSplit::Stabilised, "2c"},
                                                                 {ImexSplit::Stabilised, "3"},
                                                                 {ImexSplit::Linearised, "2c"},
                                                                 {ImexSplit::Linearised, "3"}};
  for (const auto &[split, scheme] : cases) {
    DynRun r;
    r.comp.stepper.formulation = Formulation::Imex;
    r.comp.stepper.imex_split = split;
    test::SmallRoughVesicle(r);
    ASSERT_EQ(r.Build(), 0);
    InitialParams ip;
    ASSERT_EQ(SetInitialComposition(r.ps, ip, r.phi), 0);
    Outcome o;
    ASSERT_EQ(Evolve(r,
                     {{"-ts_type", "arkimex"},
                      {"-ts_arkimex_type", scheme},
                      {"-ts_adapt_type", "none"},
                      {"-ts_dt", "0.02"},
                      {"-ts_max_time", "50"}},
                     &o),
              0);
    const char *name = split == ImexSplit::Linearised ? "linearised" : "stabilised";
    std::printf("  arkimex %-5s IMEX %s, fixed dt 0.02: steps %5d drift %.2e\n", scheme, name,
                (int)o.steps, o.drift);
    EXPECT_NEAR(o.tf, 50.0, 1e-9) << scheme << " " << name;
    EXPECT_LT(o.drift, 1e-10) << scheme << " " << name;
  }
}

// A small Fourier mode about phi0 = 0 on a perfect square lattice is an exact eigenvector of the
// discrete Laplacian (translation invariance); its growth rate must match the dispersion relation
//   CH: s = M* lambda (-kappa lambda + V*''(0)),   LG: s = -Gamma* (-kappa lambda + V*''(0)),
// with lambda the operator's own eigenvalue, to 1%.
static PetscErrorCode GrowthRate(Dynamics dyn, LaplacianType lap, int k, double *measured,
                                 double *predicted) {
  DynRun r;
  PetscFunctionBeginUser;
  r.g.shape = Shape::Patch;
  r.g.patch_side = 16.0;
  r.g.jitter = 0.0;
  r.g.anneal_steps = 0;
  r.sp.laplacian = lap;
  r.fe.coupling = Coupling::None;
  r.comp.dynamics = dyn;
  r.comp.stat = CompositionStat::None;
  PetscCall(r.Build());
  Vec f;
  PetscCall(VecDuplicate(r.phi, &f));
  PetscCall(test::FillField(r.ps, f, [&](const Vec3 &x) { return ModeValue(r.g, k, x); }));
  ModeError me;
  PetscCall(LaplacianModeError(r.s, r.g, r.lap, k, &me));
  const double lam = me.rq, f2 = r.fe.d2V(0.0);
  *predicted = dyn == Dynamics::CahnHilliard ? r.comp.mobility * lam * (-r.fe.kappa * lam + f2)
                                             : -r.comp.gamma * (-r.fe.kappa * lam + f2);
  const double eps = 1e-7, tend = 1.0 / std::abs(*predicted);
  PetscCall(VecCopy(f, r.phi));
  PetscCall(VecScale(r.phi, eps));
  char tbuf[32];
  snprintf(tbuf, sizeof(tbuf), "%.10g", tend);
  Outcome o;
  PetscCall(Evolve(r,
                   {{"-ts_type", "bdf"},
                    {"-ts_bdf_order", "3"},
                    {"-ts_max_time", tbuf},
                    {"-ts_rtol", "1e-9"},
                    {"-ts_atol", "1e-16"},
                    {"-ts_dt", "1e-4"}},
                   &o));
  PetscScalar a, ff;
  PetscCall(VecDot(r.phi, f, &a));
  PetscCall(VecDot(f, f, &ff));
  *measured = std::log(a / ff / eps) / o.tf;
  PetscCall(VecDestroy(&f));
  PetscFunctionReturn(0);
}

TEST(LinearStability, FourierModesFollowTheDispersionRelation) {
  for (auto dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg})
    for (auto lap : {LaplacianType::Seed, LaplacianType::Brookshaw})
      for (int k : {1, 2}) {
        double s = 0, p = 1;
        ASSERT_EQ(GrowthRate(dyn, lap, k, &s, &p), 0);
        std::printf("  %s %-9s k = %d: growth rate %.6e, dispersion relation %.6e\n",
                    dyn == Dynamics::CahnHilliard ? "CH" : "LG", LaplacianNames()[(int)lap].c_str(),
                    k, s, p);
        EXPECT_NEAR(s / p, 1.0, 0.01);
      }
}

// On the sphere: an eigenvector of the (symmetric) Brookshaw operator from SLEPc near the l = 2
// eigenvalue -6/R^2; the perturbation grows or decays at the rate its eigenvalue predicts.
TEST(LinearStability, SphericalModeFollowsTheDispersionRelation) {
  DynRun r;
  r.g = test::Sphere(2000, 2.0, Surface::Smooth, 200);
  r.sp.sigma = test::SigmaFor(r.g);
  r.sp.laplacian = LaplacianType::Brookshaw;
  r.fe.coupling = Coupling::None;
  r.comp.stat = CompositionStat::None;
  for (auto dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg}) {
    DynRun q;
    q.g = r.g;
    q.sp = r.sp;
    q.fe = r.fe;
    q.comp = r.comp;
    q.comp.dynamics = dyn;
    ASSERT_EQ(q.Build(), 0);
    Vec v;
    VecDuplicate(q.phi, &v);
    double lam = 0;
    ASSERT_EQ(NearestEigenpair(q.lap, -6.0 / (12.6 * 12.6), true, &lam, v), 0);
    const double f2 = q.fe.d2V(0.0);
    const double pred = dyn == Dynamics::CahnHilliard ? q.comp.mobility * lam * (-lam + f2)
                                                      : -q.comp.gamma * (-lam + f2);
    const double eps = 1e-7;
    VecCopy(v, q.phi);
    VecScale(q.phi, eps);
    char tbuf[32];
    snprintf(tbuf, sizeof(tbuf), "%.10g", 1.0 / std::abs(pred));
    Outcome o;
    ASSERT_EQ(Evolve(q,
                     {{"-ts_type", "bdf"},
                      {"-ts_bdf_order", "3"},
                      {"-ts_max_time", tbuf},
                      {"-ts_rtol", "1e-9"},
                      {"-ts_atol", "1e-16"},
                      {"-ts_dt", "1e-4"}},
                     &o),
              0);
    PetscScalar a, vv;
    VecDot(q.phi, v, &a);
    VecDot(v, v, &vv);
    const double s = std::log(a / vv / eps) / o.tf;
    std::printf(
        "  %s on the sphere, eigenvalue %.6e (exact -6/R^2 = %.6e): growth %.6e, predicted %.6e\n",
        dyn == Dynamics::CahnHilliard ? "CH" : "LG", lam, -6.0 / (12.6 * 12.6), s, pred);
    EXPECT_NEAR(s / pred, 1.0, 0.01);
    VecDestroy(&v);
  }
}

// On the seed's operator the factored preconditioner (local roots, ILU(2) and ILU(0)) keeps GMRES
// at or below 15 iterations per Newton step over a 4x range of N and four decades of dt
// (measured 2.0-13.3, the most at N = 2400 and dt = 10 us; the symmetric operator's bound is
// the test ch_solver_bound),
// each dt taken at a state of the run where the adaptive BDF takes such steps:
// 1e-3 us on the seed's random state, 0.1 us after 10 us, 10 us after 200 us (three fixed BDF
// steps from the state the adaptive run reached).
TEST(CahnHilliard, KrylovIterationsPerNewtonStepBounded) {
  struct Stage {
    const char *dt, *t_state;
  };
  const Stage stages[] = {{"1e-3", "0"}, {"0.1", "10"}, {"10", "200"}};
  for (PetscInt n : {600, 1200, 2400}) {
    DynRun r;
    r.g = test::Sphere(n, 2.0, Surface::Smooth, 50);
    r.sp.sigma = test::SigmaFor(r.g);
    ASSERT_EQ(r.Build(), 0);
    InitialParams ip;
    ASSERT_EQ(SetInitialComposition(r.ps, ip, r.phi), 0);
    Vec phi;
    ASSERT_EQ(VecDuplicate(r.phi, &phi), 0);
    double t_now = 0.0;
    for (const auto &st : stages) {
      TS ts;
      if (std::atof(st.t_state) > t_now) { // the adaptive run up to the stage's state
        std::vector<std::pair<const char *, const char *>> opts = {
            {"-ts_type", "bdf"},  {"-ts_adapt_type", "basic"}, {"-ts_rtol", "1e-3"},
            {"-ts_atol", "1e-3"}, {"-ts_dt", "1e-3"},          {"-ts_max_time", st.t_state}};
        SetOptions(opts);
        ASSERT_EQ(r.problem.CreateTS(r.phi, &ts), 0);
        ASSERT_EQ(TSSetTime(ts, t_now), 0);
        ASSERT_EQ(TSSolve(ts, r.phi), 0);
        TSDestroy(&ts);
        ClearOptions(opts);
        t_now = std::atof(st.t_state);
      }
      VecCopy(r.phi, phi);
      const std::string tmax = std::to_string(3 * std::atof(st.dt));
      std::vector<std::pair<const char *, const char *>> opts = {{"-ts_type", "bdf"},
                                                                 {"-ts_adapt_type", "none"},
                                                                 {"-ts_dt", st.dt},
                                                                 {"-ts_max_time", tmax.c_str()}};
      SetOptions(opts);
      ASSERT_EQ(r.problem.CreateTS(phi, &ts), 0);
      ASSERT_EQ(TSSolve(ts, phi), 0);
      PetscInt newton, krylov, steps;
      TSConvergedReason reason;
      TSGetSNESIterations(ts, &newton);
      TSGetKSPIterations(ts, &krylov);
      TSGetStepNumber(ts, &steps);
      TSGetConvergedReason(ts, &reason);
      TSDestroy(&ts);
      ClearOptions(opts);
      const double per = newton ? (double)krylov / newton : 0.0;
      std::printf("  N %5d state t = %-3s dt %-5s steps %d Newton %3d Krylov %4d per Newton %.1f\n",
                  (int)n, st.t_state, st.dt, (int)steps, (int)newton, (int)krylov, per);
      std::fflush(stdout);
      EXPECT_EQ(reason, TS_CONVERGED_TIME) << "N " << n << " dt " << st.dt;
      EXPECT_EQ(steps, 3) << "N " << n << " dt " << st.dt;
      EXPECT_GT(newton, 0);
      EXPECT_LE(per, 15.0) << "N " << n << " dt " << st.dt;
    }
    VecDestroy(&phi);
  }
}

// Newton's initial guess is clipped to the last state's phi range (-comp_clip_guess) and its
// iterates to that range widened by 0.1 of its width (-comp_newton_bound). Both change Newton's
// path, not the equations of the step: the clipped and the unclipped runs keep sum phi to
// round-off and end within the TS tolerance of each other (the printed figure). The BDF2
// extrapolation does overshoot the range here, so the guess clip is exercised; the iterate bound
// is not reached at this N (it is at N = 1e6: docs/performance.md).
TEST(CahnHilliard, ClippedNewtonSolvesTheSameSteps) {
  Vec phi[2];
  PetscInt clips[2][2];
  for (int clip = 0; clip < 2; ++clip) {
    DynRun r;
    r.g = test::Sphere(1200, 2.0, Surface::Smooth, 50);
    r.sp.sigma = test::SigmaFor(r.g);
    r.comp.solver.clip_guess = clip;
    r.comp.solver.newton_bound = clip ? 0.1 : -1.0;
    ASSERT_EQ(r.Build(), 0);
    InitialParams ip;
    ASSERT_EQ(SetInitialComposition(r.ps, ip, r.phi), 0);
    Outcome o;
    ASSERT_EQ(Evolve(r,
                     {{"-ts_type", "bdf"},
                      {"-ts_adapt_type", "basic"},
                      {"-ts_rtol", "1e-3"},
                      {"-ts_atol", "1e-3"},
                      {"-ts_dt", "1e-3"},
                      {"-ts_max_time", "100"}},
                     &o),
              0);
    EXPECT_EQ(o.reason, TS_CONVERGED_TIME);
    EXPECT_LT(o.drift, 1e-12) << "clip " << clip;
    clips[clip][0] = r.problem.newton_guards().guess_clips();
    clips[clip][1] = r.problem.newton_guards().iterate_clips();
    ASSERT_EQ(VecDuplicate(r.phi, &phi[clip]), 0);
    ASSERT_EQ(VecCopy(r.phi, phi[clip]), 0);
  }
  EXPECT_EQ(clips[0][0] + clips[0][1], 0);
  EXPECT_GT(clips[1][0], 0);
  PetscReal diff, size;
  ASSERT_EQ(VecNorm(phi[0], NORM_INFINITY, &size), 0);
  ASSERT_EQ(VecAXPY(phi[1], -1.0, phi[0]), 0);
  ASSERT_EQ(VecNorm(phi[1], NORM_INFINITY, &diff), 0);
  std::printf("  guesses clipped at %d particle-solves, iterates at %d; largest difference of phi "
              "at 100 us %.2e\n",
              (int)clips[1][0], (int)clips[1][1], (double)diff);
  EXPECT_LT(diff, 1e-3 * size); // the TS tolerance (rtol = atol = 1e-3); measured 3.6e-5
  for (Vec &v : phi)
    VecDestroy(&v);
}

// -comp_newton_bound_its: a stage fails (SNES_DIVERGED_FUNCTION_DOMAIN, so that the TS retries
// it with a smaller step) at its k-th clipped iterate, instead of iterating on to -snes_max_it.
// With a bound of 0 and no physical range the iterates may not leave the range of the noisy
// initial state, which one long step of spinodal growth must: every iterate is clipped, and the
// stage fails at iterate k. With 0 for the count the stage runs to -snes_max_it.
TEST(CahnHilliard, ClippedIteratesFailTheStage) {
  for (int k : {2, 5, 0}) {
    DynRun r;
    r.g = test::Sphere(1200, 2.0, Surface::Smooth, 50);
    r.sp.sigma = test::SigmaFor(r.g);
    r.comp.solver.newton_bound = 0.0;
    r.comp.solver.newton_bound_its = k;
    r.comp.stepper.range_margin = -1.0;
    ASSERT_EQ(r.Build(), 0);
    InitialParams ip;
    ASSERT_EQ(SetInitialComposition(r.ps, ip, r.phi), 0);
    Outcome o;
    ASSERT_EQ(Evolve(r,
                     {{"-ts_type", "beuler"},
                      {"-ts_adapt_type", "none"},
                      {"-ts_dt", "5"},
                      {"-ts_max_steps", "1"},
                      {"-ts_max_snes_failures", "1"},
                      {"-snes_max_it", "12"}},
                     &o, true), // the failed stage ends the solve
              0);
    std::printf("  -comp_newton_bound_its %d: %s after %d Newton iterations, %d particle-iterates "
                "clipped\n",
                k, SNESConvergedReasons[o.snes_reason], (int)o.snes_its,
                (int)r.problem.newton_guards().iterate_clips());
    EXPECT_EQ(o.snes_reason, k ? SNES_DIVERGED_FUNCTION_DOMAIN : SNES_DIVERGED_MAX_IT);
    EXPECT_EQ(o.snes_its, k ? k : 12);
    EXPECT_EQ(r.problem.newton_guards().bound_failures(), k ? 1 : 0);
  }
}

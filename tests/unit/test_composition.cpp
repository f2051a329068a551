#include "composition_fixture.hpp"

using namespace spamguv;

// The shared fixture with phi = 0.05 +- 0.8 (seeded noise).
struct CompFixture : test::CompositionRun {
  PetscErrorCode Build() {
    InitialParams ip;
    PetscFunctionBeginUser;
    PetscCall(CompositionRun::Build());
    ip.type = InitialType::Noise;
    ip.amplitude = 0.8;
    ip.mean = 0.05;
    PetscCall(SetInitialComposition(ps, ip, phi));
    PetscFunctionReturn(0);
  }
};

// Taylor test of the TS residual: || F(u + e v, udot + a e v) - F(u, udot) - e J v || = O(e^2),
// with J = dF/du + a dF/dudot from the IJacobian (or dR/du for the explicit form).
static PetscErrorCode TaylorRates(CompFixture &f, double *rate, double *remainder) {
  TS ts;
  Vec v, u1, udot, udot1, f0, f1, jv;
  Mat a, p;
  const double shift = 7.0;
  PetscFunctionBeginUser;
  PetscCall(f.problem.CreateTS(f.phi, &ts));
  PetscCall(VecDuplicate(f.phi, &v));
  PetscCall(VecDuplicate(f.phi, &u1));
  PetscCall(VecDuplicate(f.phi, &udot));
  PetscCall(VecDuplicate(f.phi, &udot1));
  PetscCall(VecDuplicate(f.phi, &f0));
  PetscCall(VecDuplicate(f.phi, &f1));
  PetscCall(VecDuplicate(f.phi, &jv));
  InitialParams ip;
  ip.type = InitialType::Noise;
  ip.seed = 9;
  PetscCall(SetInitialComposition(f.ps, ip, v));
  PetscCall(VecSet(udot, 0.3));
  PetscCall(TSGetIJacobian(ts, &a, &p, nullptr, nullptr));
  const bool explicit_form = f.problem.formulation() == Formulation::Explicit;
  // IMEX: the implicit part F alone, against its own Jacobian
  const PetscBool imex = f.problem.formulation() == Formulation::Imex ? PETSC_TRUE : PETSC_FALSE;
  if (explicit_form) {
    PetscCall(TSGetRHSJacobian(ts, &a, &p, nullptr, nullptr));
    PetscCall(TSComputeRHSJacobian(ts, 0.0, f.phi, a, p));
    PetscCall(TSComputeRHSFunction(ts, 0.0, f.phi, f0));
  } else {
    PetscCall(TSComputeIJacobian(ts, 0.0, f.phi, udot, shift, a, p, imex));
    PetscCall(TSComputeIFunction(ts, 0.0, f.phi, udot, f0, imex));
  }
  PetscCall(MatMult(a, v, jv));
  double err[2];
  for (int k = 0; k < 2; ++k) {
    const double e = 1e-4 / (1 << k);
    PetscCall(VecWAXPY(u1, e, v, f.phi));
    PetscCall(VecWAXPY(udot1, shift * e, v, udot));
    if (explicit_form)
      PetscCall(TSComputeRHSFunction(ts, 0.0, u1, f1));
    else
      PetscCall(TSComputeIFunction(ts, 0.0, u1, udot1, f1, imex));
    PetscCall(VecAXPY(f1, -1.0, f0));
    PetscCall(VecAXPY(f1, -e, jv));
    PetscCall(VecNorm(f1, NORM_2, &err[k]));
  }
  *rate = std::log2(err[0] / err[1]);
  double jn;
  PetscCall(VecNorm(jv, NORM_2, &jn));
  *remainder = err[1] / (0.5e-4 * jn);
  for (Vec *w : {&v, &u1, &udot, &udot1, &f0, &f1, &jv})
    PetscCall(VecDestroy(w));
  PetscCall(TSDestroy(&ts));
  PetscFunctionReturn(0);
}

struct JacCase {
  Dynamics dyn;
  Potential pot;
  Coupling cpl;
  CompositionStat stat;
  Formulation form;
  ChPreconditioner pc =
      ChPreconditioner::Factored; // CH: factored and mixed use the matrix-free Jacobian
};

TEST(Composition, JacobiansAreExact) {
  std::vector<JacCase> cases;
  for (auto dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg})
    for (auto pot : {Potential::Landau, Potential::Quartic})
      for (auto cpl : {Coupling::Quadratic, Coupling::Linear})
        cases.push_back({dyn, pot, cpl, CompositionStat::Feedback, Formulation::Implicit});
  cases.push_back({Dynamics::LandauGinzburg, Potential::Landau, Coupling::Quadratic,
                   CompositionStat::Projection, Formulation::Implicit});
  for (auto pot : {Potential::Landau, Potential::Quartic}) // the assembled CH Jacobian
    cases.push_back({Dynamics::CahnHilliard, pot, Coupling::Quadratic, CompositionStat::Feedback,
                     Formulation::Implicit, ChPreconditioner::Assembled});
  cases.push_back({Dynamics::CahnHilliard, Potential::Landau, Coupling::Quadratic,
                   CompositionStat::Feedback, Formulation::Imex});
  cases.push_back({Dynamics::LandauGinzburg, Potential::Quartic, Coupling::Linear,
                   CompositionStat::Feedback, Formulation::Imex});
  for (const auto &c : cases) {
    CompFixture f;
    test::SmallRoughVesicle(f);
    f.fe.potential = c.pot;
    f.fe.coupling = c.cpl;
    f.comp.dynamics = c.dyn;
    f.comp.stat = c.stat;
    f.comp.stepper.formulation = c.form;
    f.comp.solver.ch_pc = c.pc;
    ASSERT_EQ(f.Build(), 0);
    // the implicit part of the IMEX split is linear: its residual is exact to round-off
    if (c.form == Formulation::Imex) PetscOptionsSetValue(nullptr, "-ts_type", "arkimex");
    double rate = 0, rem = 1;
    ASSERT_EQ(TaylorRates(f, &rate, &rem), 0);
    if (c.form == Formulation::Imex) {
      PetscOptionsClearValue(nullptr, "-ts_type");
      EXPECT_LT(rem, 1e-9); // linear: the Taylor remainder is round-off
    } else {
      EXPECT_GT(rate, 1.9) << "dynamics " << (int)c.dyn << " potential " << (int)c.pot
                           << " coupling " << (int)c.cpl << " stat " << (int)c.stat << " pc "
                           << (int)c.pc;
    }
  }
}

// The CH stage's Krylov and Newton settings come from options/defaults/ch-krylov.opts, a
// command-line value wins over the file's, and none of the file's options is left behind.
TEST(Composition, ChSolveSettingsComeFromTheDefaultsFile) {
  for (bool user : {false, true}) {
    CompFixture f;
    test::SmallRoughVesicle(f);
    ASSERT_EQ(f.Build(), 0);
    if (user) PetscOptionsSetValue(nullptr, "-ksp_gmres_restart", "37");
    TS ts;
    SNES snes;
    KSP ksp;
    SNESLineSearch ls;
    KSPType type;
    SNESLineSearchType lstype;
    PetscReal rtol, atol, dtol;
    PetscInt maxit, restart;
    ASSERT_EQ(f.problem.CreateTS(f.phi, &ts), 0);
    TSGetSNES(ts, &snes);
    SNESGetKSP(snes, &ksp);
    SNESGetLineSearch(snes, &ls);
    KSPGetType(ksp, &type);
    KSPGetTolerances(ksp, &rtol, &atol, &dtol, &maxit);
    KSPGMRESGetRestart(ksp, &restart);
    SNESLineSearchGetType(ls, &lstype);
    EXPECT_STREQ(type, KSPGMRES);
    EXPECT_EQ(rtol, 1e-2);
    EXPECT_EQ(atol, 1e-50);
    EXPECT_EQ(maxit, 500);
    EXPECT_EQ(restart, user ? 37 : 100);
    EXPECT_STREQ(lstype, SNESLINESEARCHBASIC);
    PetscBool left;
    PetscOptionsHasName(nullptr, nullptr, "-ksp_rtol", &left);
    EXPECT_FALSE(left);
    PetscOptionsHasName(nullptr, nullptr, "-snes_linesearch_type", &left);
    EXPECT_FALSE(left);
    if (user) PetscOptionsClearValue(nullptr, "-ksp_gmres_restart");
    TSDestroy(&ts);
  }
}

// mu is the variational derivative of the discrete energy when L is symmetric (Brookshaw):
// E(phi + e v) - E(phi) = e (A/N) mu.v + O(e^2).
static PetscErrorCode EnergyDerivativeRate(CompFixture &f, double *rate) {
  Vec v, mu, u1;
  FreeEnergy e0, e1;
  PetscScalar dot;
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(f.phi, &v));
  PetscCall(VecDuplicate(f.phi, &mu));
  PetscCall(VecDuplicate(f.phi, &u1));
  InitialParams ip;
  ip.type = InitialType::Noise;
  ip.seed = 3;
  PetscCall(SetInitialComposition(f.ps, ip, v));
  PetscCall(f.problem.model().ChemicalPotential(f.phi, mu));
  PetscCall(VecDot(mu, v, &dot));
  PetscCall(f.problem.model().Energy(f.phi, &e0));
  const double w = f.g.Area() / f.ps.size();
  double err[2];
  for (int k = 0; k < 2; ++k) {
    const double e = 1e-3 / (1 << k);
    PetscCall(VecWAXPY(u1, e, v, f.phi));
    PetscCall(f.problem.model().Energy(u1, &e1));
    err[k] = std::abs(e1.total() - e0.total() - e * w * dot);
  }
  *rate = std::log2(err[0] / err[1]);
  PetscCall(VecDestroy(&v));
  PetscCall(VecDestroy(&mu));
  PetscCall(VecDestroy(&u1));
  PetscFunctionReturn(0);
}

TEST(Composition, ChemicalPotentialIsTheEnergyDerivative) {
  for (auto pot : {Potential::Landau, Potential::Quartic}) {
    CompFixture f;
    f.g = test::Sphere(600, 2.0, Surface::Smooth, 50);
    f.sp.sigma = test::SigmaFor(f.g);
    f.sp.laplacian = LaplacianType::Brookshaw;
    f.fe.potential = pot;
    ASSERT_EQ(f.Build(), 0);
    double rate = 0;
    ASSERT_EQ(EnergyDerivativeRate(f, &rate), 0);
    EXPECT_GT(rate, 1.9);
  }
}

TEST(Composition, BadInput) {
  FreeEnergyParams fe;
  fe.n = 2;
  fe.m = 2;
  EXPECT_NE(test::Quietly([&] { return fe.Check(PETSC_COMM_SELF); }), 0);
  fe = FreeEnergyParams{};
  fe.potential = Potential::Quartic; // only the quartic potential reads and checks its wells
  fe.c_alpha = 1;
  fe.c_beta = -1;
  EXPECT_NE(test::Quietly([&] { return fe.Check(PETSC_COMM_SELF); }), 0);
  CompositionParams comp;
  comp.mobility = -1;
  EXPECT_NE(test::Quietly([&] { return comp.Check(PETSC_COMM_SELF); }), 0);
  comp = CompositionParams{};
  comp.gamma = 0;
  EXPECT_NE(test::Quietly([&] { return comp.Check(PETSC_COMM_SELF); }), 0);
}

// ClipToRange against a worked example: [-3, 0, 0.5, 2] clipped to [-1, 1] is [-1, 0, 0.5, 1];
// the clipped-off amount (-2 + 1 = -1) goes back as -1/4 on every entry, so the sum -0.5 stays;
// without keep_sum the clip is plain. Entries inside the range are untouched by the clip itself.
TEST(Composition, ClipToRangeKeepsTheSum) {
  const PetscScalar in[4] = {-3.0, 0.0, 0.5, 2.0};
  const double kept[4] = {-1.25, -0.25, 0.25, 0.75}, plain[4] = {-1.0, 0.0, 0.5, 1.0};
  for (int keep = 0; keep < 2; ++keep) {
    Vec x;
    ASSERT_EQ(VecCreateSeq(PETSC_COMM_SELF, 4, &x), 0);
    const PetscInt idx[4] = {0, 1, 2, 3};
    ASSERT_EQ(VecSetValues(x, 4, idx, in, INSERT_VALUES), 0);
    ASSERT_EQ(VecAssemblyBegin(x), 0);
    ASSERT_EQ(VecAssemblyEnd(x), 0);
    PetscInt count = -1;
    ASSERT_EQ(ClipToRange(x, -1.0, 1.0, keep, &count), 0);
    EXPECT_EQ(count, 2);
    const PetscScalar *a;
    ASSERT_EQ(VecGetArrayRead(x, &a), 0);
    for (int i = 0; i < 4; ++i)
      EXPECT_NEAR(PetscRealPart(a[i]), keep ? kept[i] : plain[i], 1e-15) << i;
    ASSERT_EQ(VecRestoreArrayRead(x, &a), 0);
    // a second clip of the plain result has nothing to do
    if (!keep) {
      ASSERT_EQ(ClipToRange(x, -1.0, 1.0, true, &count), 0);
      EXPECT_EQ(count, 0);
    }
    VecDestroy(&x);
  }
}

TEST(InitialComposition, RandomHasZeroMeanAndExpressionsEvaluate) {
  ParticleSet ps;
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, test::Sphere(500, 2.0, Surface::Raw), 1.0, ps, nullptr),
            0);
  Vec phi;
  ps.CreateField("phi", &phi);
  InitialParams ip;
  ASSERT_EQ(SetInitialComposition(ps, ip, phi), 0);
  PetscScalar s;
  VecSum(phi, &s);
  EXPECT_LT(std::abs(s), 1e-12);
  ip.type = InitialType::Expression;
  ip.expression = "z / 12.6 + cos(phi) * sin(theta)";
  ASSERT_EQ(SetInitialComposition(ps, ip, phi), 0);
  const PetscScalar *a;
  VecGetArrayRead(phi, &a);
  double err = 0;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    const Vec3 &x = ps.pos()[i];
    err = std::max(err, std::abs(a[i] - (x.z() / 12.6 + x.x() / x.norm())));
  }
  VecRestoreArrayRead(phi, &a);
  EXPECT_LT(err, 1e-12);
  ip.expression = "z +* 2";
  EXPECT_NE(test::Quietly([&] { return SetInitialComposition(ps, ip, phi); }), 0);
  VecDestroy(&phi);
}

// The correlated noise has the covariance it names: over 32 seeds and 500 point pairs each at
// distance d in random directions, <f(x) f(x + d e)> = exp(-d^2 / (2 l^2)) for d = 0, l, 2 l,
// with the sampling error of the estimate (standard error about 0.01).
TEST(InitialComposition, CorrelatedNoiseHasTheGaussianCovariance) {
  const double l = 1.5, ds[3] = {0.0, l, 2.0 * l};
  const int seeds = 32, pairs = 500;
  for (double d : ds) {
    std::vector<double> per_seed;
    for (int seed = 1; seed <= seeds; ++seed) {
      const RandomField f(seed, l);
      double c = 0.0;
      for (int p = 0; p < pairs; ++p) {
        const Vec3 x(20.0 * Uniform01(99, 0, p), 20.0 * Uniform01(99, 1, p),
                     20.0 * Uniform01(99, 2, p));
        const double z = 2.0 * Uniform01(99, 3, p) - 1.0, a = 2.0 * M_PI * Uniform01(99, 4, p),
                     r = std::sqrt(1.0 - z * z);
        c += f(x) * f(x + d * Vec3(r * std::cos(a), r * std::sin(a), z));
      }
      per_seed.push_back(c / pairs);
    }
    double mean = 0.0, var = 0.0;
    for (double c : per_seed)
      mean += c / seeds;
    for (double c : per_seed)
      var += (c - mean) * (c - mean) / (seeds - 1);
    const double exact = std::exp(-0.5 * d * d / (l * l)), se = std::sqrt(var / seeds);
    std::printf("  d = %.2f um: covariance %.4f, exact %.4f, standard error %.4f\n", d, mean, exact,
                se);
    EXPECT_NEAR(mean, exact, 0.04);
  }
}

// Observed temporal orders of fixed-step schemes and the spatial order of the corrected operator's
// linearised CH mode rate, through the same runners as -study temporal and -study spatial.
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"
#include "test_util.hpp"

using namespace spamguv;

// A smooth problem: N = 600 sphere, no curvature coupling, phi0 = two low modes, 2 us.
static void SmoothSphere(SceneProblem &sc) {
  sc.g = test::Sphere(600, 2.0, Surface::Smooth, 200);
  sc.sp.sigma = test::SigmaFor(sc.g);
  sc.fe.coupling = Coupling::None;
  sc.ip.type = InitialType::Expression;
  sc.ip.expression = "0.3*z/12.6+0.2*x*y/158.76";
}

// Runs the reference scheme from sc.phi0 to 2 us into ref; phi gets the same layout.
static void Reference(const SceneProblem &sc, const SchemeContext &ctx, const char *scheme,
                      Vec *ref, Vec *phi) {
  VecDuplicate(sc.phi0, ref);
  VecDuplicate(sc.phi0, phi);
  SchemeSpec rs;
  SchemeResult rr;
  ASSERT_EQ(ParseScheme(PETSC_COMM_SELF, "test", scheme, &rs), 0);
  ASSERT_EQ(RunScheme(ctx, rs, sc.phi0, *ref, &rr), 0);
  ASSERT_TRUE(rr.ok) << rr.reason;
}

static double Rate(double e0, double e1, double dt0, double dt1) {
  return std::log(e0 / e1) / std::log(dt0 / dt1);
}

// Fixed steps 0.2 and 0.1 us against rk/5dp at rtol = atol = 1e-13: observed order above the
// design order - 0.3. bdf3 and bdf4 start with steps of dt^(k/2) growing by 1.2 to dt (PETSc's
// BDF raises its order one step at a time); that start-up spans 0.9 of the 2 us at dt = 0.2, so
// they are measured at 0.1 and 0.05 us, in the asymptotic range (docs/studies.md).
TEST(TemporalConvergence, FixedStepSchemesReachTheirDesignOrder) {
  SceneProblem sc;
  SmoothSphere(sc);
  ASSERT_EQ(sc.Build(PETSC_COMM_SELF), 0);
  SchemeContext ctx = sc.Context(2.0);
  Vec ref = nullptr, phi = nullptr;
  Reference(sc, ctx, "rk/5dp:1e-13", &ref, &phi);
  if (HasFatalFailure()) return;
  for (const char *name : {"beuler", "cn", "bdf2", "bdf3", "bdf4", "arkimexfi/2c", "arkimexfi/3",
                           "arkimexfi/4", "rosw/ra34pw2", "rk/3bs", "rk/4"}) {
    double e[2];
    int order = 0;
    const double dt0 = std::string(name) == "bdf3" || std::string(name) == "bdf4" ? 0.1 : 0.2;
    for (int k = 0; k < 2; ++k) {
      SchemeSpec s;
      SchemeResult r;
      ASSERT_EQ(FixedStepScheme(PETSC_COMM_SELF, "test", name, dt0 / (1 << k), &s), 0);
      TightSolves(&s);
      order = s.design_order;
      ASSERT_EQ(RunScheme(ctx, s, sc.phi0, phi, &r), 0);
      ASSERT_TRUE(r.ok) << name << ": " << r.reason;
      ASSERT_EQ(RelativeDistance(phi, ref, &e[k]), 0);
    }
    const double p = Rate(e[0], e[1], dt0, dt0 / 2);
    std::printf("  %-14s design %d: errors %.3e %.3e, observed order %.2f\n", name, order, e[0],
                e[1], p);
    EXPECT_GT(p, order - 0.3) << name;
  }
  VecDestroy(&ref);
  VecDestroy(&phi);
}

// Work-precision on the small smooth problem through the runner of -study workprecision: for
// every adaptive implicit scheme the error against a tight reference falls as the tolerance
// tightens from 1e-3 to 1e-4 to 1e-5.
TEST(WorkPrecision, ErrorFallsAsTheToleranceTightens) {
  SceneProblem sc;
  SmoothSphere(sc);
  ASSERT_EQ(sc.Build(PETSC_COMM_SELF), 0);
  SchemeContext ctx = sc.Context(2.0);
  Vec ref = nullptr, phi = nullptr;
  Reference(sc, ctx, "bdf:1e-9", &ref, &phi);
  if (HasFatalFailure()) return;
  for (const char *name : {"beuler", "cn", "bdf", "bdf4", "arkimexfi", "rosw"}) {
    double e[3];
    for (int k = 0; k < 3; ++k) {
      const std::string text = std::string(name) + ":1e-" + std::to_string(3 + k);
      SchemeSpec s;
      SchemeResult r;
      ASSERT_EQ(ParseScheme(PETSC_COMM_SELF, "test", text, &s), 0);
      ASSERT_EQ(RunScheme(ctx, s, sc.phi0, phi, &r), 0);
      ASSERT_TRUE(r.ok) << text << ": " << r.reason;
      ASSERT_EQ(RelativeDistance(phi, ref, &e[k]), 0);
    }
    std::printf("  %-10s tol 1e-3, 1e-4, 1e-5: errors %.2e %.2e %.2e\n", name, e[0], e[1], e[2]);
    EXPECT_LT(e[1], e[0]) << name;
    EXPECT_LT(e[2], e[1]) << name;
  }
  VecDestroy(&ref);
  VecDestroy(&phi);
}

// Linearised CH rate of Y_3^0 about phi = 1 with the corrected operator, N = 1000 -> 4000 (h
// halved, support 24 -> 30 neighbours): error against the exact rate falls with order above 2.
TEST(SpatialConvergence, CorrectedModeRateConverges) {
  const PetscInt n[2] = {1000, 4000};
  double e[2];
  for (int k = 0; k < 2; ++k) {
    SceneProblem sc;
    sc.g = test::Sphere(n[k], 2.0, Surface::Smooth, 200);
    sc.sp.sigma = test::SigmaFor(sc.g);
    sc.sp.laplacian = LaplacianType::Corrected;
    sc.sp.corrected_neighbours = k == 0 ? 24 : 30;
    sc.fe.coupling = Coupling::None;
    ASSERT_EQ(sc.Build(PETSC_COMM_SELF), 0);
    CompositionProblem problem;
    ASSERT_EQ(problem.Setup(sc.surf, sc.lap, nullptr, sc.fe, sc.comp, sc.g.Area()), 0);
    Vec u;
    Mat j;
    VecDuplicate(sc.phi0, &u);
    VecSet(u, 1.0);
    ASSERT_EQ(problem.model().Linearisation(u, &j), 0);
    double sh;
    ASSERT_EQ(ModeRate(sc.surf, sc.g, j, 3, &sh), 0);
    const double lam = -12.0 / (12.6 * 12.6), s = sc.comp.mobility * lam * (-lam + sc.fe.d2V(1.0));
    e[k] = std::abs(sh - s) / std::abs(s);
    std::printf("  N = %d: rate %.8e, exact %.8e, error %.3e\n", (int)n[k], sh, s, e[k]);
    VecDestroy(&u);
  }
  const double p = std::log(e[0] / e[1]) / std::log(2.0);
  std::printf("  observed order %.2f\n", p);
  EXPECT_GT(p, 2.0);
  EXPECT_LT(e[1], 1e-3);
}

// Stiffness and extreme parameters: SLEPc spectra against the sphere's exact one, predicted
// against observed explicit stability limits, and stiff or extreme runs that must stay bounded
// and conservative, or stop with a reason.
#include "spamguv/operators/spectrum.hpp"
#include "spamguv/studies/scene_problem.hpp"
#include "spamguv/studies/study.hpp"
#include "test_util.hpp"

using namespace spamguv;

// Lowest eigenvalues of the corrected operator (N = 4000, rho* = 2, annealed) from SLEPc
// shift-and-invert against -l(l+1)/R^2, l = 1..4. Its Rayleigh quotients are within 1e-4 of the
// exact values at this N (docs/studies.md) and each exact eigenvalue is (2l+1)-fold, so the nearest
// discrete eigenvalue lies within the splitting of the cluster; the tolerance 1e-3 allows that.
TEST(Stiffness, CorrectedLaplacianEigenvaluesMatchTheSphere) {
  SceneProblem sc;
  sc.g = test::Sphere(4000, 2.0, Surface::Smooth, 200);
  sc.sp.sigma = test::SigmaFor(sc.g);
  sc.sp.laplacian = LaplacianType::Corrected;
  sc.fe.coupling = Coupling::None;
  ASSERT_EQ(sc.Build(PETSC_COMM_SELF), 0);
  Vec v;
  VecDuplicate(sc.phi0, &v);
  for (int l = 1; l <= 4; ++l) {
    const double exact = -l * (l + 1.0) / (12.6 * 12.6);
    double lam = 0;
    ASSERT_EQ(NearestEigenpair(sc.lap, exact, false, &lam, v), 0);
    std::printf("  l = %d: SLEPc %.10e, exact %.10e, relative error %.2e\n", l, lam, exact,
                std::abs(lam / exact - 1));
    EXPECT_NEAR(lam / exact, 1.0, 1e-3) << "l = " << l;
  }
  VecDestroy(&v);
}

// Forward Euler and RK4 on the CH and LG Jacobians at the uniform phi = 1 (seed operator, N = 600):
// the limits 2/|lambda_max| and 2.785/|lambda_max| from SLEPc against bisection, within 10%.
TEST(Stiffness, ExplicitLimitMatchesTheSpectrum) {
  SceneProblem sc;
  sc.g = test::Sphere(600, 2.0, Surface::Smooth, 200);
  sc.sp.sigma = test::SigmaFor(sc.g);
  sc.fe.coupling = Coupling::None;
  sc.comp.stat = CompositionStat::None;
  sc.ip.type = InitialType::Noise;
  sc.ip.mean = 1.0;
  sc.ip.amplitude = 1e-4;
  ASSERT_EQ(sc.Build(PETSC_COMM_SELF), 0);
  Vec u;
  VecDuplicate(sc.phi0, &u);
  VecSet(u, 1.0);
  for (Dynamics dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg}) {
    SchemeContext ctx = sc.Context(1.0);
    ctx.comp.dynamics = dyn;
    ctx.blowup = 1.01;
    CompositionProblem problem;
    ASSERT_EQ(problem.Setup(sc.surf, sc.lap, nullptr, ctx.fe, ctx.comp, ctx.area), 0);
    Mat j;
    double lmax, imag;
    ASSERT_EQ(problem.model().Linearisation(u, &j), 0);
    ASSERT_EQ(LargestMagnitudeEigenvalue(j, false, &lmax, &imag), 0);
    EXPECT_LT(lmax, 0.0);
    EXPECT_LT(std::abs(imag), 1e-8 * std::abs(lmax));
    for (const auto &[name, boundary] :
         std::vector<std::pair<std::string, double>>{{"euler", 2.0}, {"rk/4", 2.785293563405282}}) {
      const double pred = boundary / std::abs(lmax);
      double obs = 0, width = 1;
      ASSERT_EQ(
          ObservedStabilityLimit(ctx, name, sc.phi0, 0.5 * pred, 2.0 * pred, 400, 6, &obs, &width),
          0);
      std::printf("  %s %-5s lambda_max %.5g: predicted dt %.4e, observed %.4e (ratio %.3f, "
                  "bracket %.1f%%)\n",
                  dyn == Dynamics::CahnHilliard ? "CH" : "LG", name.c_str(), lmax, pred, obs,
                  obs / pred, 100 * width);
      EXPECT_NEAR(obs / pred, 1.0, 0.1) << name;
    }
  }
  VecDestroy(&u);
}

// The rightmost eigenvalue of the CH and LG Jacobians (corrected operator, N = 600) against the
// sphere's exact linear rates: at phi = 0 (spinodal) the fastest growth, l = 3 for CH and the
// uniform mode for LG; at phi = 1 (a well) the slowest decay, l = 1 for CH. The corrected l = 1
// eigenvalue is within 1.2e-3 of -2/R^2 at this N, and the rates inherit that error, so 3e-3.
TEST(Stiffness, RightmostEigenvalueIsTheSphereLinearRate) {
  SceneProblem sc;
  sc.g = test::Sphere(600, 2.0, Surface::Smooth, 200);
  sc.sp.sigma = test::SigmaFor(sc.g);
  sc.sp.laplacian = LaplacianType::Corrected;
  sc.fe.coupling = Coupling::None;
  sc.comp.stat = CompositionStat::None;
  ASSERT_EQ(sc.Build(PETSC_COMM_SELF), 0);
  Vec u, ones;
  VecDuplicate(sc.phi0, &u);
  VecDuplicate(sc.phi0, &ones);
  VecSet(ones, 1.0);
  for (double phi_u : {0.0, 1.0}) {
    VecSet(u, phi_u);
    for (Dynamics dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg}) {
      CompositionParams comp = sc.comp;
      comp.dynamics = dyn;
      CompositionProblem problem;
      ASSERT_EQ(problem.Setup(sc.surf, sc.lap, nullptr, sc.fe, comp, 4 * M_PI * 12.6 * 12.6), 0);
      Mat j;
      double right = 0, imag = 1, sphere = 0;
      ASSERT_EQ(problem.model().Linearisation(u, &j), 0);
      ASSERT_EQ(JacobianRightmost(sc.g.radius, sc.fe, comp, phi_u, j, ones, &right, &imag, &sphere),
                0);
      std::printf("  %s phi = %g: rightmost %.8g, sphere %.8g, relative error %.2e\n",
                  dyn == Dynamics::CahnHilliard ? "CH" : "LG", phi_u, right, sphere,
                  std::abs(right / sphere - 1));
      EXPECT_NEAR(right / sphere, 1.0, 3e-3);
      // the corrected operator is not symmetric: the split (2l+1)-fold cluster may carry imaginary
      // parts of the order of its splitting (measured 1.8e-6 relative for l = 3)
      EXPECT_LT(std::abs(imag), 1e-4 * std::abs(right));
      EXPECT_EQ(right > 0, phi_u == 0.0); // growth exactly in the spinodal
    }
  }
  VecDestroy(&u);
  VecDestroy(&ones);
}

// The N = 600 rough vesicle with random phi0 and one parameter pushed far from Table 1.
struct Extreme {
  const char *what;
  double mobility_factor = 1, a_factor = 1, lambda_factor = 1;
  const char *scheme = "bdf:1e-3";
  double t_end = 10, dt0 = 1e-3;
  PetscInt n = 600;
};

static PetscErrorCode RunExtreme(const Extreme &x, SchemeResult *r, double *drift, double *phimax) {
  SceneProblem sc;
  PetscFunctionBeginUser;
  sc.g = test::Sphere(x.n, 2.0, Surface::Rough, 100);
  sc.g.bumps = 20;
  sc.sp.sigma = test::SigmaFor(sc.g);
  sc.comp.mobility *= x.mobility_factor;
  sc.fe.a_star *= x.a_factor;
  sc.fe.lambda_star *= x.lambda_factor;
  PetscCall(sc.Build(PETSC_COMM_SELF));
  SchemeContext ctx = sc.Context(x.t_end);
  SchemeSpec s;
  PetscCall(ParseScheme(PETSC_COMM_SELF, "test", x.scheme, &s));
  char dt0[32];
  std::snprintf(dt0, sizeof(dt0), "%g", x.dt0);
  if (!s.fixed) s.options.push_back({"-ts_dt", dt0});
  Vec phi;
  PetscCall(VecDuplicate(sc.phi0, &phi));
  PetscCall(RunScheme(ctx, s, sc.phi0, phi, r));
  PetscScalar s0, s1;
  PetscReal n0;
  PetscCall(VecSum(sc.phi0, &s0));
  PetscCall(VecSum(phi, &s1));
  PetscCall(VecNorm(sc.phi0, NORM_1, &n0));
  PetscCall(VecNorm(phi, NORM_INFINITY, phimax));
  *drift = std::abs(s1 - s0) / n0;
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

// Implicit BDF (adaptive) stays bounded (|phi| <= 1.5; the wells sit at +-1) and conservative
// (1e-10).
TEST(StiffCases, ImplicitRunsStayBoundedAndConservative) {
  const std::vector<Extreme> cases = {
      {"mobility x 1000", 1000, 1, 1},
      {"a* x 100 (deep wells)", 1, 100, 1},
      {"Lambda* x 10", 1, 1, 10},
      {"initial dt 100 us over 700 us", 1, 1, 1, "bdf:1e-3", 700, 100},
      {"N = 8000 (sigma 0.71 um), 2 us", 1, 1, 1, "bdf:1e-3", 2, 1e-3, 8000},
  };
  for (const auto &x : cases) {
    SchemeResult r;
    double drift = 1, pmax = 0;
    ASSERT_EQ(RunExtreme(x, &r, &drift, &pmax), 0) << x.what;
    std::printf("  %-32s %s: %4d steps, %3d rejected, max |phi| %.4f, drift %.1e, cpu %.2f s %s\n",
                x.what, r.ok ? "ok" : "FAILED", (int)r.steps, (int)r.rejections, pmax, drift, r.cpu,
                r.reason.c_str());
    EXPECT_TRUE(r.ok) << x.what << ": " << r.reason;
    EXPECT_LT(pmax, 1.5) << x.what;
    EXPECT_LT(drift, 1e-10) << x.what;
  }
}

// Explicit Euler far past its limit (about 0.1 us here) is stopped, with finite values, by the
// physical-range check of its first stage (-comp_range_margin), before the blow-up check sees it.
TEST(StiffCases, ExplicitPastItsLimitIsStopped) {
  SchemeResult r;
  double drift, pmax;
  Extreme x{"euler at 1 us"};
  x.scheme = "euler@1";
  ASSERT_EQ(RunExtreme(x, &r, &drift, &pmax), 0);
  std::printf("  euler@1: %s after %d steps (t = %g us), max |phi| %.3g\n", r.reason.c_str(),
              (int)r.steps, r.t_final, pmax);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("phi left the physical range"), std::string::npos);
  EXPECT_TRUE(std::isfinite(pmax));
  EXPECT_LT(r.t_final, 10.0);
}

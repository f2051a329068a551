#include "spamguv/operators/curvature.hpp"
#include "spamguv/operators/operators.hpp"
#include "test_util.hpp"

using namespace spamguv;

struct CurvFixture {
  GeometryParams g;
  SpamParams sp;
  CurvatureParams curv;
  ParticleSet ps;
  SpamSurface s;
  PetscErrorCode Build() {
    PetscFunctionBeginUser;
    PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ps, nullptr));
    PetscCall(s.Setup(ps, sp, g, &curv));
    PetscFunctionReturn(0);
  }
};

// Sum of principal curvatures of the ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 at x, with the
// outward normal (so -2/R on a sphere).
static double EllipsoidCurvature(const Vec3 &ax, const Vec3 &x) {
  const double a2 = ax[0] * ax[0], b2 = ax[1] * ax[1], c2 = ax[2] * ax[2];
  const double q = x[0] * x[0] / (a2 * a2) + x[1] * x[1] / (b2 * b2) + x[2] * x[2] / (c2 * c2);
  return (x.squaredNorm() - a2 - b2 - c2) / (a2 * b2 * c2 * std::pow(q, 1.5));
}

TEST(Curvature, QuadricFitOnTheSphere) {
  CurvFixture f;
  f.g = test::Sphere(0, 2.0, Surface::Smooth, 1000);
  f.curv.estimator = CurvatureEstimator::Quadric;
  ASSERT_EQ(f.Build(), 0);
  const PetscScalar *h, *n;
  VecGetArrayRead(f.s.curvature(), &h);
  VecGetArrayRead(f.s.normals(), &n);
  double herr = 0, nerr = 0;
  for (PetscInt i = 0; i < f.ps.owned(); ++i) {
    herr = std::max(herr, std::abs(h[i] * 12.6 / 2 + 1));
    nerr = std::max(
        nerr, (Vec3(n[3 * i], n[3 * i + 1], n[3 * i + 2]) - f.ps.pos()[i].normalized()).norm());
  }
  VecRestoreArrayRead(f.s.curvature(), &h);
  VecRestoreArrayRead(f.s.normals(), &n);
  EXPECT_LT(herr, 0.01); // H = -2/R to 1% at every particle
  // normal error: quartic height term aliased into the slope, (h/R)^3 / 8 = 1.7e-3 times the
  // asymmetry of a neighbourhood
  EXPECT_LT(nerr, 1e-4);
}

static PetscErrorCode EllipsoidError(double width, double *rms) {
  CurvFixture f;
  f.g.shape = Shape::Ellipsoid;
  f.g.axes = Vec3(12.6, 10.0, 8.0);
  f.g.rho_star = 8.0;
  f.g.anneal_steps = 200;
  f.curv.estimator = CurvatureEstimator::Quadric;
  f.curv.width = width;
  PetscFunctionBeginUser;
  PetscCall(f.Build());
  const PetscScalar *h;
  double err2 = 0, ref2 = 0;
  PetscCall(VecGetArrayRead(f.s.curvature(), &h));
  for (PetscInt i = 0; i < f.ps.owned(); ++i) {
    const double e = EllipsoidCurvature(f.g.axes, f.ps.pos()[i]);
    err2 += (h[i] - e) * (h[i] - e);
    ref2 += e * e;
  }
  PetscCall(VecRestoreArrayRead(f.s.curvature(), &h));
  *rms = std::sqrt(err2 / ref2);
  PetscFunctionReturn(0);
}

// Against the analytic mean curvature of an ellipsoid: the fit's truncation error falls as the
// square of the fit radius (observed order above 1.8 for radius 3 -> 1.5 sigma).
TEST(Curvature, QuadricFitOnTheEllipsoid) {
  double e3 = 1, e15 = 1;
  ASSERT_EQ(EllipsoidError(3.0, &e3), 0);
  ASSERT_EQ(EllipsoidError(1.5, &e15), 0);
  std::printf("  ellipsoid H rms error: width 3 sigma %.3e, 1.5 sigma %.3e, order %.2f\n", e3, e15,
              std::log2(e3 / e15));
  EXPECT_LT(e15, 0.01);
  EXPECT_GT(std::log2(e3 / e15), 1.8);
}

// The density estimator: grad rho = -(rho0/R) n and lap rho = -2 rho0 / R^2 in the continuum
// limit on a sphere; the calibrated Omega then gives <H> = -2/R by Eq 45.
TEST(Curvature, DensityLaplacianOnTheSphere) {
  CurvFixture f;
  f.g = test::Sphere(0, 2.0, Surface::Smooth, 1000);
  ASSERT_EQ(f.Build(), 0);
  const CurvatureReport &r = f.s.curvature_report();
  const double rho0 = f.ps.size() / f.g.Area(), exact = -2 * rho0 / (12.6 * 12.6);
  EXPECT_NEAR(r.mean_lap_rho / exact, 1.0, 0.03);
  EXPECT_NEAR(r.mean_h, -2 / 12.6, 1e-12);
  EXPECT_NEAR(r.apparent_radius, -2 / r.mean_lap_rho, 1e-12);
}

TEST(Curvature, BadInput) {
  CurvatureParams curv;
  curv.width = 0.5;
  EXPECT_NE(test::Quietly([&] { return curv.Check(PETSC_COMM_SELF); }), 0);
  curv.width = 3;
  curv.omega = -1;
  EXPECT_NE(test::Quietly([&] { return curv.Check(PETSC_COMM_SELF); }), 0);
}

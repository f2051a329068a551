#include "spamguv/geometry.hpp"
#include "test_util.hpp"

#include <algorithm>

using namespace spamguv;

struct VesicleStats {
  double max_offset = 0, rho_min = 1e9, rho_max = 0;
  PetscInt n = 0;
};

static PetscErrorCode Stats(const GeometryParams &g, double sigma, VesicleStats *st) {
  ParticleSet ps;
  SpamSurface s;
  SpamParams sp;
  sp.sigma = sigma;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sigma, ps, nullptr));
  PetscCall(s.Setup(ps, sp, g, nullptr));
  const double rho0 = ps.size() * ps.mass() / g.Area();
  const PetscScalar *r;
  PetscCall(VecGetArrayRead(s.density(), &r));
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    st->max_offset = std::max(st->max_offset, std::abs(SurfaceOffset(g, ps.pos()[i])));
    st->rho_min = std::min(st->rho_min, r[i] / rho0);
    st->rho_max = std::max(st->rho_max, r[i] / rho0);
  }
  PetscCall(VecRestoreArrayRead(s.density(), &r));
  st->n = ps.size();
  PetscFunctionReturn(0);
}

TEST(Vesicle, ParticleCountFromReducedDensity) {
  GeometryParams g; // Eq 44: N = rho* A / sigma^2 = 2 * 4 pi 12.6^2
  EXPECT_EQ(g.ParticleCount(1.0), 3990);
  g.shape = Shape::Patch;
  g.patch_side = 20.0;
  EXPECT_EQ(g.ParticleCount(1.0), 28 * 28); // a full square lattice near 800
}

TEST(Vesicle, SmoothAnnealStaysOnTheSphereWithUniformDensity) {
  // rho* = 2: ~6 neighbours, the self term is 80% of rho and rho_i scatters by up to 20%
  VesicleStats st;
  ASSERT_EQ(Stats(test::Sphere(0, 2.0, Surface::Smooth, 3000), 1.0, &st), 0);
  EXPECT_LT(st.max_offset, 1e-12);
  EXPECT_GT(st.rho_min, 0.85);
  EXPECT_LT(st.rho_max, 1.20);
  // rho* = 8: ~25 neighbours, within 5% of rho0 (the SPH density is biased high by ~1%)
  VesicleStats dense;
  ASSERT_EQ(Stats(test::Sphere(4000, 8.0, Surface::Smooth, 1500), std::sqrt(8.0 * 4 * M_PI * 12.6 * 12.6 / 4000), &dense), 0);
  EXPECT_GT(dense.rho_min, 0.95);
  EXPECT_LT(dense.rho_max, 1.05);
}

TEST(Vesicle, RoughAnnealStaysInItsBand) {
  VesicleStats st;
  GeometryParams g = test::Sphere(0, 2.0, Surface::Rough, 300);
  ASSERT_EQ(Stats(g, 1.0, &st), 0);
  EXPECT_LE(st.max_offset, g.constraint_tol * (1 + 1e-9));
  EXPECT_GT(st.max_offset, 0.5 * g.constraint_tol);
}

TEST(Vesicle, EllipsoidParticlesOnTheEllipsoid) {
  GeometryParams g;
  g.shape = Shape::Ellipsoid;
  g.anneal_steps = 200;
  VesicleStats st;
  ASSERT_EQ(Stats(g, 1.0, &st), 0);
  EXPECT_LT(st.max_offset, 1e-12);
}

static PetscErrorCode Positions(const GeometryParams &g, std::vector<Vec3> *x) {
  ParticleSet ps;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(PETSC_COMM_SELF, g, 1.0, ps, nullptr));
  x->assign(ps.pos().begin(), ps.pos().begin() + ps.owned());
  PetscFunctionReturn(0);
}

TEST(Vesicle, DeterministicFromTheSeed) {
  GeometryParams g = test::Sphere(800, 2.0, Surface::Smooth, 100);
  std::vector<Vec3> a, b, c;
  ASSERT_EQ(Positions(g, &a), 0);
  ASSERT_EQ(Positions(g, &b), 0);
  g.seed = 2;
  ASSERT_EQ(Positions(g, &c), 0);
  ASSERT_EQ(a.size(), b.size());
  bool same = true, differs = false;
  for (size_t i = 0; i < a.size(); ++i) {
    same = same && a[i] == b[i];
    differs = differs || a[i] != c[i];
  }
  EXPECT_TRUE(same);
  EXPECT_TRUE(differs);
}

TEST(Vesicle, BadInputIsRejected) {
  GeometryParams g;
  EXPECT_EQ(g.Check(PETSC_COMM_SELF, 1.0), 0);
  EXPECT_NE(test::Quietly([&] { return g.Check(PETSC_COMM_SELF, 0.0); }), 0);
  g.radius = -1;
  EXPECT_NE(test::Quietly([&] { return g.Check(PETSC_COMM_SELF, 1.0); }), 0);
  g = GeometryParams{};
  g.rho_star = 0;
  EXPECT_NE(test::Quietly([&] { return g.Check(PETSC_COMM_SELF, 1.0); }), 0);
  g = GeometryParams{};
  g.n_particles = 9;
  EXPECT_NE(test::Quietly([&] { return g.Check(PETSC_COMM_SELF, 1.0); }), 0);
}

#include "spamguv/geometry/geometry.hpp"
#include "spamguv/particles/neighbours.hpp"
#include "spamguv/physics/initial.hpp"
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
  ASSERT_EQ(Stats(test::Sphere(4000, 8.0, Surface::Smooth, 1500),
                  std::sqrt(8.0 * 4 * M_PI * 12.6 * 12.6 / 4000), &dense),
            0);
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

static double Azimuth(const Vec3 &x) {
  return std::atan2(x.y(), x.x());
}

// The band order permutes the lattice: particle k sits exactly at lattice site site(k), each band
// of BandSize(N) sites keeps its own sites, ordered by azimuth, and the seeded random composition
// follows the site, not the index.
TEST(Vesicle, BandOrderPermutesTheLattice) {
  GeometryParams g = test::Sphere(3000, 2.0, Surface::Raw);
  const double sigma = test::SigmaFor(g);
  ParticleSet lat, band;
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, sigma, lat, nullptr), 0);
  g.order = ParticleOrder::Bands;
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, sigma, band, nullptr), 0);
  const PetscInt n = band.size(), b = BandSize(n, g.band_rows);
  ASSERT_EQ(n, 3000);
  EXPECT_EQ(b, 388); // 4 sqrt(3000 pi)
  std::vector<int> seen(n, 0);
  PetscInt moved = 0, out_of_band = 0, unsorted = 0, misplaced = 0;
  for (PetscInt k = 0; k < n; ++k) {
    const PetscInt s = band.site(k);
    ASSERT_GE(s, 0);
    ASSERT_LT(s, n);
    ++seen[s];
    moved += s != k;
    out_of_band += s / b != k / b;
    misplaced += band.pos()[k] != lat.pos()[s];
    if (k % b != 0) unsorted += Azimuth(band.pos()[k]) < Azimuth(band.pos()[k - 1]);
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), n) << "not a permutation";
  EXPECT_GT(moved, n / 2);
  EXPECT_EQ(out_of_band, 0);
  EXPECT_EQ(misplaced, 0);
  EXPECT_EQ(unsorted, 0);
  InitialParams ip; // random: uniform in [-1, 1] per site, mean removed
  Vec pl, pb;
  ASSERT_EQ(lat.CreateField("phi", &pl), 0);
  ASSERT_EQ(band.CreateField("phi", &pb), 0);
  ASSERT_EQ(SetInitialComposition(lat, ip, pl), 0);
  ASSERT_EQ(SetInitialComposition(band, ip, pb), 0);
  const PetscScalar *a, *c;
  VecGetArrayRead(pl, &a);
  VecGetArrayRead(pb, &c);
  double diff = 0;
  for (PetscInt k = 0; k < n; ++k)
    diff = std::max(diff, std::abs(c[k] - a[band.site(k)]));
  EXPECT_LT(diff, 1e-15); // the removed mean is summed in another order
  VecRestoreArrayRead(pl, &a);
  VecRestoreArrayRead(pb, &c);
  VecDestroy(&pl);
  VecDestroy(&pb);
}

// Largest index distance |i - j| over the neighbour pairs within the cutoff, and the mean
// number of distinct cache lines of x (8 doubles) that the neighbours of a slice of 8
// consecutive rows span: what a product y = L x reads of x per slice.
static void IndexLocality(const GeometryParams &g, double sigma, PetscInt *max, double *lines) {
  ParticleSet ps;
  NeighbourList nl;
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, sigma, ps, nullptr), 0);
  ASSERT_EQ(nl.Build(ps, sigma, 0.0), 0);
  double total = 0;
  PetscInt slices = 0;
  *max = 0;
  std::vector<PetscInt> seen;
  for (PetscInt s = 0; 8 * s < ps.owned(); ++s, ++slices) {
    seen.clear();
    for (PetscInt i = 8 * s; i < std::min<PetscInt>(ps.owned(), 8 * s + 8); ++i)
      for (const PetscInt *j = nl.begin(i); j != nl.end(i); ++j) {
        *max = std::max(*max, std::abs(*j - i));
        seen.push_back(*j / 8);
      }
    std::sort(seen.begin(), seen.end());
    total += std::unique(seen.begin(), seen.end()) - seen.begin();
  }
  *lines = total / slices;
}

// A band is 4 rows of particles tall at the equator (taller elsewhere) and the cutoff at rho* = 2
// is sqrt(2) spacings, so every neighbour lies in the particle's band or the next: |i - j| < 2 B.
// Successive particles of a band are neighbours, so a slice of 8 rows reads few lines of x; the
// lattice's index goes round the sphere at the golden angle, so that successive particles are
// far apart and each has its own neighbours (at Fibonacci numbers of sites, a smaller index span).
TEST(Vesicle, BandOrderPutsNeighboursCloseInIndex) {
  GeometryParams g = test::Sphere(20000, 2.0, Surface::Raw);
  const double sigma = test::SigmaFor(g);
  PetscInt max_lat, max_band;
  double lines_lat, lines_band;
  IndexLocality(g, sigma, &max_lat, &lines_lat);
  g.order = ParticleOrder::Bands;
  IndexLocality(g, sigma, &max_band, &lines_band);
  const PetscInt b = BandSize(20000, g.band_rows);
  EXPECT_LT(max_band, 2 * b);
  EXPECT_LT(lines_band, 0.5 * lines_lat) << "bands " << lines_band << ", lattice " << lines_lat;
  std::printf("x lines per slice of 8 rows: lattice %.1f, bands %.1f; largest |i - j|: lattice %d, "
              "bands %d\n",
              lines_lat, lines_band, (int)max_lat, (int)max_band);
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

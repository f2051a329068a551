// Accuracy of the corrected Laplacian against the exact spectrum -l(l+1)/R^2 of the sphere.
#include "spamguv/operators/spectrum.hpp"
#include "spamguv/studies/study.hpp"
#include "test_util.hpp"

using namespace spamguv;

static PetscErrorCode MaxRayleighError(GeometryParams g, double neighbours, int lmax, double *err,
                                       double *mean_neighbours) {
  SpamParams sp;
  ParticleSet ps;
  SpamSurface s;
  Mat lap;
  PetscFunctionBeginUser;
  sp.sigma = test::SigmaFor(g);
  sp.laplacian = LaplacianType::Corrected;
  sp.corrected_neighbours = neighbours;
  PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ps, nullptr));
  PetscCall(s.Setup(ps, sp, g, nullptr));
  PetscCall(s.AssembleLaplacian(LaplacianType::Corrected, &lap));
  *err = 0;
  for (int l = 1; l <= lmax; ++l) {
    ModeError e;
    PetscCall(LaplacianModeError(s, g, lap, l, &e));
    *err = std::max(*err, e.rayleigh);
  }
  PetscInt mn;
  PetscCall(s.MinNeighbours(s.corrected_support(), &mn));
  *mean_neighbours = mn;
  PetscCall(MatDestroy(&lap));
  PetscFunctionReturn(0);
}

// The acceptance level: within 1% for l <= 10 at N = 16000 with >= 20 neighbours,
// on annealed and on jittered (unannealed) particles.
TEST(CorrectedLaplacian, WithinOnePercentAtN16000) {
  for (Surface surf : {Surface::Smooth, Surface::Raw}) {
    double err = 1, nmin = 0;
    ASSERT_EQ(MaxRayleighError(test::Sphere(16000, 2.0, surf, 200), 30, 10, &err, &nmin), 0);
    EXPECT_GE(nmin, 20);
    EXPECT_LT(err, 0.01) << (surf == Surface::Raw ? "jittered" : "annealed");
  }
}

// h halved per level (N x 4) with the neighbour count growing (x 1.25): observed order of the
// eigenvalue error of l = 8 above 1.8. Cheap levels: N = 1000, 4000, 16000 on jittered points.
TEST(CorrectedLaplacian, ObservedOrderUnderRefinement) {
  const PetscInt n[3] = {1000, 4000, 16000};
  const double nb[3] = {24, 30, 37.5};
  double e[3], nmin;
  for (int k = 0; k < 3; ++k) {
    GeometryParams g = test::Sphere(n[k], 2.0, Surface::Raw);
    SpamParams sp;
    ParticleSet ps;
    SpamSurface s;
    Mat lap;
    ModeError me;
    sp.sigma = test::SigmaFor(g);
    sp.laplacian = LaplacianType::Corrected;
    sp.corrected_neighbours = nb[k];
    ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ps, nullptr), 0);
    ASSERT_EQ(s.Setup(ps, sp, g, nullptr), 0);
    ASSERT_EQ(s.AssembleLaplacian(LaplacianType::Corrected, &lap), 0);
    ASSERT_EQ(LaplacianModeError(s, g, lap, 8, &me), 0);
    e[k] = me.pointwise;
    MatDestroy(&lap);
    (void)nmin;
  }
  for (int k = 0; k < 2; ++k) {
    const double rate = std::log2(e[k] / e[k + 1]);
    std::printf("  N %d -> %d: pointwise error %.3e -> %.3e, observed order %.2f\n", (int)n[k],
                (int)n[k + 1], e[k], e[k + 1], rate);
    EXPECT_GT(rate, 1.8);
  }
}

// Largest relative eigenvalue error over l = 1..lmax of the cotangent Laplacian: eigenvalue k of
// the (l + 1)^2 lowest belongs to the l with l^2 <= k < (l + 1)^2.
static PetscErrorCode CotangentEigenvalueError(GeometryParams g, int lmax, double *err) {
  SpamParams sp;
  ParticleSet ps;
  SpamSurface s;
  Mat lap;
  std::vector<double> eig;
  PetscFunctionBeginUser;
  sp.sigma = test::SigmaFor(g);
  PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ps, nullptr));
  PetscCall(s.Setup(ps, sp, g, nullptr));
  PetscCall(s.AssembleLaplacian(LaplacianType::Cotangent, &lap));
  PetscCall(SurfaceEigenvalues(lap, s.lumped_areas(), (lmax + 1) * (lmax + 1), &eig));
  *err = 0;
  for (int l = 1; l <= lmax; ++l)
    for (int k = l * l; k < (l + 1) * (l + 1); ++k) {
      const double exact = -l * (l + 1.0) / (g.radius * g.radius);
      *err = std::max(*err, std::abs(eig[k] - exact) / std::abs(exact));
    }
  PetscCall(MatDestroy(&lap));
  PetscFunctionReturn(0);
}

// The acceptance level of the cotangent Laplacian: every eigenvalue of l <= 10 within 0.5% at
// N = 40962, and an observed order >= 1.8 in the spacing h ~ N^-1/2 from N = 10242, on jittered
// and on annealed particles.
TEST(CotangentLaplacian, EigenvaluesConvergeAtSecondOrder) {
  for (Surface surf : {Surface::Raw, Surface::Smooth}) {
    double e[2];
    const PetscInt n[2] = {10242, 40962};
    for (int k = 0; k < 2; ++k)
      ASSERT_EQ(CotangentEigenvalueError(test::Sphere(n[k], 2.0, surf, 300), 10, &e[k]), 0);
    const double order = std::log(e[0] / e[1]) / std::log(std::sqrt((double)n[1] / n[0]));
    std::printf("  %s: l <= 10 eigenvalue error %.3f%% (N = 10242) -> %.3f%% (N = 40962), order "
                "%.2f in h\n",
                surf == Surface::Raw ? "jittered" : "annealed", 100 * e[0], 100 * e[1], order);
    EXPECT_LT(e[1], 0.005);
    EXPECT_GT(order, 1.8);
  }
}

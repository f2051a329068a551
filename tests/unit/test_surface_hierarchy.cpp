// The fixed multigrid hierarchy of the surface Laplacian (SurfaceHierarchy, docs/theory.md 7.3):
// made once from K = -W L of a sphere's cotangent Laplacian, its V-cycle reduces the residual of
// K + W D at a rate that depends neither on the shift D (from the Laplacian end to the mass end)
// nor on N, for a uniform D and for one that varies by a factor 19 across the sphere.
// (The mass end converges in one cycle; the Laplacian end sets the rate.)
#include "spamguv/solvers/surface_hierarchy.hpp"
#include "test_util.hpp"

#include <cmath>
#include <cstdio>

using namespace spamguv;

namespace {

struct Sphere {
  GeometryParams g;
  SpamParams sp;
  ParticleSet ps;
  SpamSurface s;
  Mat stiff = nullptr;
  ~Sphere() { MatDestroy(&stiff); }
  PetscErrorCode Build(PetscInt n) {
    Mat lap;
    PetscFunctionBeginUser;
    g = test::Sphere(n, 2.0, Surface::Raw);
    g.radius = 20.0;
    sp.sigma = test::SigmaFor(g);
    PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ps, nullptr));
    PetscCall(s.Setup(ps, sp, g, nullptr));
    PetscCall(s.AssembleLaplacian(LaplacianType::Cotangent, &lap));
    PetscCall(MatDuplicate(lap, MAT_COPY_VALUES, &stiff));
    PetscCall(MatScale(stiff, -1.0));
    PetscCall(MatDiagonalScale(stiff, s.lumped_areas(), nullptr));
    PetscCall(MatDestroy(&lap));
    PetscFunctionReturn(0);
  }
};

// The asymptotic residual reduction per V-cycle on K + W D, D = theta m (1 + 0.9 vary z / R),
// m = mean_i K_ii / w_i: the geometric mean over cycles 3 to 12 of the stationary iteration
PetscErrorCode Rate(const Sphere &sph, const SurfaceHierarchy &h, double theta, bool vary,
                    double *rate) {
  Mat a;
  Vec d, b, x, w = sph.s.lumped_areas();
  PC pc;
  PetscRandom rnd;
  PetscInt n;
  PetscFunctionBeginUser;
  PetscCall(MatDuplicate(sph.stiff, MAT_COPY_VALUES, &a));
  PetscCall(MatCreateVecs(a, &d, &b));
  PetscCall(VecDuplicate(b, &x));
  PetscCall(MatGetDiagonal(a, d));
  PetscCall(VecPointwiseDivide(d, d, w));
  PetscScalar mean;
  PetscCall(VecSum(d, &mean));
  PetscCall(VecGetSize(d, &n));
  const double m = PetscRealPart(mean) / n;
  PetscCall(test::FillField(sph.ps, d, [&](const Vec3 &p) {
    return theta * m * (vary ? 1.0 + 0.9 * p[2] / p.norm() : 1.0);
  }));
  PetscCall(VecPointwiseMult(d, d, w));
  PetscCall(MatDiagonalSet(a, d, ADD_VALUES));
  PetscCall(PCCreate(PETSC_COMM_SELF, &pc));
  PetscCall(PCSetOperators(pc, a, a));
  PetscCall(h.Configure(pc));
  PetscCall(PCSetUp(pc));
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetSeed(rnd, 11));
  PetscCall(PetscRandomSeed(rnd));
  PetscCall(VecSetRandom(b, rnd));
  // r <- r - A B r: the residual of x <- x + B r, from x = 0
  PetscReal norms[13];
  PetscCall(VecNorm(b, NORM_2, &norms[0]));
  for (int k = 1; k <= 12; ++k) {
    PetscCall(PCApply(pc, b, x));
    PetscCall(MatMult(a, x, d));
    PetscCall(VecAXPY(b, -1.0, d));
    PetscCall(VecNorm(b, NORM_2, &norms[k]));
  }
  *rate = std::pow(norms[12] / norms[2], 0.1);
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(PCDestroy(&pc));
  PetscCall(VecDestroy(&d));
  PetscCall(VecDestroy(&b));
  PetscCall(VecDestroy(&x));
  PetscCall(MatDestroy(&a));
  PetscFunctionReturn(0);
}

} // namespace

TEST(SurfaceHierarchy, VCycleRateIndependentOfShiftAndN) {
  double worst[2] = {0.0, 0.0};
  const PetscInt sizes[2] = {2562, 40962};
  for (int k = 0; k < 2; ++k) {
    Sphere sph;
    ASSERT_EQ(sph.Build(sizes[k]), 0);
    SurfaceHierarchy h;
    ASSERT_EQ(h.Build(sph.stiff), 0);
    EXPECT_GE(h.Levels(), 3);
    for (double theta : {1e-6, 1e-3, 1e-1, 1.0, 1e3})
      for (bool vary : {false, true}) {
        double rate = 1.0;
        ASSERT_EQ(Rate(sph, h, theta, vary, &rate), 0);
        std::printf("N %6d, %d levels, theta %7.0e%s: rate %.3f\n", (int)sizes[k], (int)h.Levels(),
                    theta, vary ? " (varying)" : "", rate);
        worst[k] = std::max(worst[k], rate);
      }
  }
  // at most 0.3 per cycle, so that the Hessian preconditioner's two cycles per factor
  // (ch_schur_preconditioner.cpp) reduce every residual at least 10-fold (measured: 0.23 at
  // N = 2562, 0.28 at 40962, at the Laplacian end), and within 0.05 of each other across the
  // 16-fold N
  EXPECT_LE(worst[0], 0.3);
  EXPECT_LE(worst[1], 0.3);
  EXPECT_LE(worst[1], worst[0] + 0.05);
}

// The Hessian CH preconditioner (docs/theory.md 7.3) with exact inner solves: GMRES at Newton's
// rtol 1e-2 needs at most the bound of the solver target (15 iterations) on the cotangent
// Laplacian of a sphere with a relaxed-shape interface, from dt = 1e-3 to 1e5, and the total
// composition goes through as J^-1 carries it.
#include "spamguv/solvers/ch_schur_preconditioner.hpp"
#include "test_util.hpp"

#include <Eigen/Dense>

#include <cmath>

using namespace spamguv;

namespace {

constexpr double kRho = 5.0, kCa = 0.3, kCb = 0.7, kKappa = 2.0, kMobility = 5.0;

struct HessianFixture {
  GeometryParams g;
  SpamParams sp;
  ParticleSet ps;
  SpamSurface s;
  Mat lap = nullptr, lap2 = nullptr;
  Vec w = nullptr, d2v = nullptr;
  ~HessianFixture() {
    MatDestroy(&lap);
    MatDestroy(&lap2);
    VecDestroy(&w);
    VecDestroy(&d2v);
  }
  // N = 2562 on R = 20 (spacing 1.4 against the interface width 2.2); phi a tanh profile about
  // z = 0.3 R, D = V''(phi) of the PFHub 1 quartic (negative inside the interface)
  PetscErrorCode Build() {
    PetscFunctionBeginUser;
    g = test::Sphere(2562, 2.0, Surface::Raw);
    g.radius = 20.0;
    sp.sigma = test::SigmaFor(g);
    PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ps, nullptr));
    PetscCall(s.Setup(ps, sp, g, nullptr));
    PetscCall(s.AssembleLaplacian(LaplacianType::Cotangent, &lap));
    PetscCall(MatMatMult(lap, lap, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &lap2));
    PetscCall(VecDuplicate(s.lumped_areas(), &w));
    PetscCall(VecCopy(s.lumped_areas(), w));
    PetscScalar sum;
    PetscCall(VecSum(w, &sum));
    PetscCall(VecScale(w, (double)ps.size() / PetscRealPart(sum)));
    PetscCall(VecDuplicate(w, &d2v));
    PetscScalar *d;
    PetscCall(VecGetArray(d2v, &d));
    const double width = std::sqrt(2 * kKappa / kRho) / (kCb - kCa);
    for (PetscInt i = 0; i < ps.owned(); ++i) {
      const Vec3 &x = ps.pos()[i];
      const double z = x[2] / x.norm(), c = 0.5 + 0.2 * std::tanh(g.radius * (z - 0.3) / width);
      d[i] = 2 * kRho * ((kCb - c) * (kCb - c) - 4 * (c - kCa) * (kCb - c) + (c - kCa) * (c - kCa));
    }
    PetscCall(VecRestoreArray(d2v, &d));
    PetscFunctionReturn(0);
  }
  // J = shift I - M L diag(V'') + M kappa L^2
  PetscErrorCode Jacobian(double shift, Mat *j) const {
    Mat ld;
    PetscFunctionBeginUser;
    PetscCall(MatDuplicate(lap2, MAT_COPY_VALUES, j));
    PetscCall(MatScale(*j, kMobility * kKappa));
    PetscCall(MatDuplicate(lap, MAT_COPY_VALUES, &ld));
    PetscCall(MatDiagonalScale(ld, nullptr, d2v));
    PetscCall(MatAXPY(*j, -kMobility, ld, SUBSET_NONZERO_PATTERN));
    PetscCall(MatShift(*j, shift));
    PetscCall(MatDestroy(&ld));
    PetscFunctionReturn(0);
  }
};

PetscErrorCode ShellApply(PC pc, Vec x, Vec y) {
  ChSchurPreconditioner *p;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &p));
  PetscCall(p->Apply(x, y));
  PetscFunctionReturn(0);
}

// GMRES iterations to rtol for J x = b, b random with W-mean zero
PetscErrorCode Iterations(const HessianFixture &f, ChSchurPreconditioner &p, double shift,
                          double rtol, PetscInt *its) {
  Mat j;
  KSP ksp;
  PC pc;
  Vec b, x;
  PetscRandom rnd;
  PetscFunctionBeginUser;
  PetscCall(f.Jacobian(shift, &j));
  PetscCall(p.Update(shift, kMobility, kKappa, f.d2v));
  PetscCall(MatCreateVecs(j, &x, &b));
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetSeed(rnd, 7));
  PetscCall(PetscRandomSeed(rnd));
  PetscCall(VecSetRandom(b, rnd));
  PetscScalar mean, total;
  PetscCall(VecDot(b, f.w, &mean));
  PetscCall(VecSum(f.w, &total));
  PetscCall(VecShift(b, -mean / total));
  PetscCall(KSPCreate(PETSC_COMM_SELF, &ksp));
  PetscCall(KSPSetType(ksp, KSPGMRES));
  PetscCall(KSPGMRESSetRestart(ksp, 200));
  PetscCall(KSPSetTolerances(ksp, rtol, 1e-50, PETSC_DEFAULT, 200));
  PetscCall(KSPSetOperators(ksp, j, j));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCSHELL));
  PetscCall(PCShellSetContext(pc, &p));
  PetscCall(PCShellSetApply(pc, ShellApply));
  PetscCall(KSPSolve(ksp, b, x));
  PetscCall(KSPGetIterationNumber(ksp, its));
  PetscCall(KSPDestroy(&ksp));
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(VecDestroy(&b));
  PetscCall(VecDestroy(&x));
  PetscCall(MatDestroy(&j));
  PetscFunctionReturn(0);
}

} // namespace

TEST(ChHessianPreconditioner, GmresIterationsBoundedFromShortToLongSteps) {
  HessianFixture f;
  ASSERT_EQ(f.Build(), 0);
  PetscOptionsSetValue(nullptr, "-ch_shifted_lap_pc_type", "lu");
  PetscOptionsSetValue(nullptr, "-ch_hessian_pc_type", "lu");
  {
    ChSchurPreconditioner p;
    ASSERT_EQ(p.SetOperators(f.lap, f.w), 0);
    for (double dt : {1e-3, 1e-1, 1e1, 1e3, 1e5}) {
      PetscInt its = 0;
      ASSERT_EQ(Iterations(f, p, 1.0 / dt, 1e-2, &its), 0);
      EXPECT_LE(its, 15) << "dt " << dt;
      std::printf("dt %8.0e: %d GMRES iterations\n", dt, (int)its);
    }
  }
  PetscOptionsClearValue(nullptr, "-ch_shifted_lap_pc_type");
  PetscOptionsClearValue(nullptr, "-ch_hessian_pc_type");
}

// sum_i w_i y_i = sum_i w_i x_i / shift for any x, with the default (inexact) inner solves
TEST(ChHessianPreconditioner, KeepsTheTotalComposition) {
  HessianFixture f;
  ASSERT_EQ(f.Build(), 0);
  ChSchurPreconditioner p;
  ASSERT_EQ(p.SetOperators(f.lap, f.w), 0);
  const double shift = 1e-3;
  ASSERT_EQ(p.Update(shift, kMobility, kKappa, f.d2v), 0);
  Vec x, y;
  PetscRandom rnd;
  ASSERT_EQ(VecDuplicate(f.w, &x), 0);
  ASSERT_EQ(VecDuplicate(f.w, &y), 0);
  ASSERT_EQ(PetscRandomCreate(PETSC_COMM_SELF, &rnd), 0);
  ASSERT_EQ(VecSetRandom(x, rnd), 0);
  ASSERT_EQ(p.Apply(x, y), 0);
  PetscScalar sx, sy;
  VecDot(x, f.w, &sx);
  VecDot(y, f.w, &sy);
  EXPECT_NEAR(PetscRealPart(sy), PetscRealPart(sx) / shift,
              1e-12 * std::fabs(PetscRealPart(sx)) / shift);
  PetscRandomDestroy(&rnd);
  VecDestroy(&x);
  VecDestroy(&y);
}

// -ch_hessian_spectral estimates lambda_min(H, W), H = W diag(V'') + kappa K, by one step of
// preconditioned steepest descent per Update from the last vector: a Rayleigh quotient, so never
// below the smallest eigenvalue, and converging to it over repeated stages. Against a dense
// eigensolve of W^-1/2 H W^-1/2; V'' < 0 inside the interface, so lambda_min lies between
// min V'' and 0.
TEST(ChHessianPreconditioner, SpectralBoundTracksTheSmallestEigenvalue) {
  HessianFixture f;
  ASSERT_EQ(f.Build(), 0);
  Mat k, dense;
  ASSERT_EQ(MatDuplicate(f.lap, MAT_COPY_VALUES, &k), 0);
  ASSERT_EQ(MatScale(k, -1.0), 0);
  ASSERT_EQ(MatDiagonalScale(k, f.w, nullptr), 0); // K = -W L
  ASSERT_EQ(MatConvert(k, MATSEQDENSE, MAT_INITIAL_MATRIX, &dense), 0);
  PetscInt n;
  ASSERT_EQ(MatGetSize(k, &n, nullptr), 0);
  const PetscScalar *a, *w, *d;
  ASSERT_EQ(MatDenseGetArrayRead(dense, &a), 0);
  ASSERT_EQ(VecGetArrayRead(f.w, &w), 0);
  ASSERT_EQ(VecGetArrayRead(f.d2v, &d), 0);
  Eigen::MatrixXd h(n, n);
  double min_d2v = 0.0;
  for (PetscInt j = 0; j < n; ++j)
    for (PetscInt i = 0; i < n; ++i) // column-major, as PETSc's dense storage
      h(i, j) = kKappa * 0.5 * (a[i + j * n] + a[j + i * n]) / std::sqrt(w[i] * w[j]) +
                (i == j ? d[i] : 0.0);
  for (PetscInt i = 0; i < n; ++i)
    min_d2v = std::min(min_d2v, d[i]);
  ASSERT_EQ(MatDenseRestoreArrayRead(dense, &a), 0);
  ASSERT_EQ(VecRestoreArrayRead(f.w, &w), 0);
  ASSERT_EQ(VecRestoreArrayRead(f.d2v, &d), 0);
  const double lambda =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(h, Eigen::EigenvaluesOnly).eigenvalues()(0);
  std::printf("lambda_min(H, W) %.6f, min V'' %.6f\n", lambda, min_d2v);
  EXPECT_LT(lambda, 0.0);
  EXPECT_GT(lambda, min_d2v);
  {
    ChSchurPreconditioner p(true, true, true);
    ASSERT_EQ(p.SetOperators(f.lap, f.w), 0);
    double est = 0.0;
    for (int stage = 0; stage < 12; ++stage) {
      ASSERT_EQ(p.Update(1e-4, kMobility, kKappa, f.d2v), 0);
      est = p.LambdaMin();
      std::printf("stage %2d: estimate %.6f\n", stage, est);
      EXPECT_GE(est, lambda - 1e-9 * std::fabs(lambda)); // a Rayleigh quotient
    }
    EXPECT_NEAR(est, lambda, 0.02 * std::fabs(min_d2v));
  }
  MatDestroy(&dense);
  MatDestroy(&k);
}

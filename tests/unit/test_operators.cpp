#include "spamguv/operators/operators.hpp"
#include "test_util.hpp"

using namespace spamguv;

struct SurfaceFixture {
  GeometryParams g;
  SpamParams sp;
  ParticleSet ps;
  SpamSurface s;
  PetscErrorCode Build(MPI_Comm comm = PETSC_COMM_SELF) {
    PetscFunctionBeginUser;
    PetscCall(BuildVesicle(comm, g, sp.sigma, ps, nullptr));
    PetscCall(s.Setup(ps, sp, g, nullptr));
    PetscFunctionReturn(0);
  }
};

// max |1^T A| (column sums) and max |A 1| (row sums) relative to the largest entry
static PetscErrorCode Sums(Mat a, double *col, double *row) {
  Vec one, out;
  double big;
  PetscFunctionBeginUser;
  PetscCall(MatCreateVecs(a, &one, &out));
  PetscCall(VecSet(one, 1.0));
  PetscCall(MatNorm(a, NORM_MAX, &big));
  PetscCall(MatMult(a, one, out));
  PetscCall(VecNorm(out, NORM_INFINITY, row));
  PetscCall(MatMultTranspose(a, one, out));
  PetscCall(VecNorm(out, NORM_INFINITY, col));
  *row /= big;
  *col /= big;
  PetscCall(VecDestroy(&one));
  PetscCall(VecDestroy(&out));
  PetscFunctionReturn(0);
}

TEST(Operators, ConservativeLaplaciansHaveZeroColumnSums) {
  SurfaceFixture f;
  f.g = test::Sphere(2000, 2.0, Surface::Smooth, 200);
  f.sp.sigma = test::SigmaFor(f.g);
  f.sp.laplacian = LaplacianType::Corrected;
  ASSERT_EQ(f.Build(), 0);
  for (auto t : {LaplacianType::Seed, LaplacianType::Brookshaw, LaplacianType::Corrected}) {
    Mat lap;
    double col, row;
    ASSERT_EQ(f.s.AssembleLaplacian(t, &lap), 0);
    ASSERT_EQ(Sums(lap, &col, &row), 0);
    EXPECT_LT(row, 1e-12) << LaplacianNames()[(int)t];
    if (t != LaplacianType::Corrected)
      EXPECT_LT(col, 1e-12) << LaplacianNames()[(int)t];
    else
      EXPECT_GT(col, 1e-6); // stated: the corrected operator is consistent, not conservative
    MatDestroy(&lap);
  }
  Mat d;
  double col, row;
  ASSERT_EQ(f.s.AssembleDivergence(&d), 0);
  Vec one, out;
  MatCreateVecs(d, &out, &one);
  VecSet(one, 1.0);
  MatMultTranspose(d, one, out);
  VecNorm(out, NORM_INFINITY, &col);
  MatNorm(d, NORM_MAX, &row);
  EXPECT_LT(col / row, 1e-12); // 1^T D = 0: the divergence conserves
  VecDestroy(&one);
  VecDestroy(&out);
  MatDestroy(&d);
}

TEST(Operators, BrookshawIsSymmetric) {
  SurfaceFixture f;
  f.g = test::Sphere(1500, 2.0, Surface::Smooth, 100);
  f.sp.sigma = test::SigmaFor(f.g);
  ASSERT_EQ(f.Build(), 0);
  Mat lap;
  ASSERT_EQ(f.s.AssembleLaplacian(LaplacianType::Brookshaw, &lap), 0);
  PetscBool sym;
  MatIsSymmetric(lap, 1e-12, &sym);
  EXPECT_TRUE(sym);
  MatDestroy(&lap);
}

// On the flat patch, rows whose support does not wrap see the plane exactly: the corrected
// operator must reproduce polynomials of its degree to round-off.
TEST(Operators, CorrectedExactForPolynomialsOnThePlane) {
  SurfaceFixture f;
  f.g.shape = Shape::Patch;
  f.g.patch_side = 20.0;
  f.g.rho_star = 2.0;
  f.g.anneal_steps = 100;
  f.sp.laplacian = LaplacianType::Corrected;
  ASSERT_EQ(f.Build(), 0);
  const double h = f.s.corrected_support();
  auto poly = [](const Vec3 &x) {
    return 1 + 2 * x.x() - x.y() + 0.3 * x.x() * x.x() - 0.2 * x.x() * x.y() + 0.5 * x.y() * x.y() +
           0.01 * std::pow(x.x(), 4) - 0.02 * x.x() * x.x() * x.y() * x.y();
  };
  auto lap_exact = [](const Vec3 &x) {
    return 0.6 + 1.0 + 0.12 * x.x() * x.x() - 0.04 * (x.x() * x.x() + x.y() * x.y());
  };
  auto grad_exact = [](const Vec3 &x) {
    return Vec3(2 + 0.6 * x.x() - 0.2 * x.y() + 0.04 * std::pow(x.x(), 3) -
                    0.04 * x.x() * x.y() * x.y(),
                -1 - 0.2 * x.x() + x.y() - 0.04 * x.x() * x.x() * x.y(), 0.0);
  };
  Mat lap, grad;
  Vec phi, lphi, gphi;
  ASSERT_EQ(f.s.AssembleLaplacian(LaplacianType::Corrected, &lap), 0);
  ASSERT_EQ(f.s.AssembleCorrectedGradient(&grad), 0);
  f.ps.CreateField("phi", &phi);
  VecDuplicate(phi, &lphi);
  f.ps.CreateVectorField("grad", &gphi);
  ASSERT_EQ(test::FillField(f.ps, phi, poly), 0);
  MatMult(lap, phi, lphi);
  MatMult(grad, phi, gphi);
  const PetscScalar *l, *gr;
  VecGetArrayRead(lphi, &l);
  VecGetArrayRead(gphi, &gr);
  double lerr = 0, gerr = 0;
  PetscInt tested = 0;
  for (PetscInt i = 0; i < f.ps.owned(); ++i) {
    const Vec3 &x = f.ps.pos()[i];
    if (x.x() < h + 0.1 || x.y() < h + 0.1 || x.x() > 20 - h - 0.1 || x.y() > 20 - h - 0.1)
      continue;
    ++tested;
    lerr = std::max(lerr, std::abs(l[i] - lap_exact(x)));
    gerr = std::max(gerr, (Vec3(gr[3 * i], gr[3 * i + 1], gr[3 * i + 2]) - grad_exact(x)).norm());
  }
  VecRestoreArrayRead(lphi, &l);
  VecRestoreArrayRead(gphi, &gr);
  EXPECT_GT(tested, 100);
  EXPECT_LT(lerr, 1e-8);
  EXPECT_LT(gerr, 1e-9);
  MatDestroy(&lap);
  MatDestroy(&grad);
  VecDestroy(&phi);
  VecDestroy(&lphi);
  VecDestroy(&gphi);
}

// On the sphere a linear field a.x has in-plane gradient P a; the corrected gradient gets it to
// the truncation error of the fit (tangent-plane height is quadratic plus O(t^4 / R^3)).
TEST(Operators, CorrectedGradientOfLinearFieldOnTheSphere) {
  SurfaceFixture f;
  f.g = test::Sphere(4000, 2.0, Surface::Smooth, 300);
  f.sp.laplacian = LaplacianType::Corrected;
  f.sp.normals = NormalSource::Exact;
  ASSERT_EQ(f.Build(), 0);
  const Vec3 a(0.3, -1.1, 0.7);
  Mat grad;
  Vec phi, gphi;
  ASSERT_EQ(f.s.AssembleCorrectedGradient(&grad), 0);
  f.ps.CreateField("phi", &phi);
  f.ps.CreateVectorField("grad", &gphi);
  ASSERT_EQ(test::FillField(f.ps, phi, [&](const Vec3 &x) { return a.dot(x); }), 0);
  MatMult(grad, phi, gphi);
  const PetscScalar *gr;
  VecGetArrayRead(gphi, &gr);
  double err = 0;
  for (PetscInt i = 0; i < f.ps.owned(); ++i) {
    const Vec3 n = f.ps.pos()[i].normalized(), exact = a - a.dot(n) * n;
    err = std::max(err, (Vec3(gr[3 * i], gr[3 * i + 1], gr[3 * i + 2]) - exact).norm() / a.norm());
  }
  VecRestoreArrayRead(gphi, &gr);
  EXPECT_LT(err, 1e-4);
  MatDestroy(&grad);
  VecDestroy(&phi);
  VecDestroy(&gphi);
}

TEST(Operators, DensityMatrixGivesDensity) {
  SurfaceFixture f;
  f.g = test::Sphere(1000, 2.0, Surface::Raw);
  f.sp.sigma = test::SigmaFor(f.g);
  ASSERT_EQ(f.Build(), 0);
  Mat w;
  Vec one, rho;
  ASSERT_EQ(f.s.AssembleDensity(&w), 0);
  MatCreateVecs(w, &one, &rho);
  VecSet(one, 1.0);
  MatMult(w, one, rho);
  VecAXPY(rho, -1.0, f.s.density());
  double e;
  VecNorm(rho, NORM_INFINITY, &e);
  EXPECT_LT(e, 1e-12);
  MatDestroy(&w);
  VecDestroy(&one);
  VecDestroy(&rho);
}

TEST(Operators, CorrectedNeedsNeighbours) {
  SurfaceFixture f;
  f.g = test::Sphere(1000, 2.0, Surface::Raw);
  f.sp.laplacian = LaplacianType::Corrected;
  f.sp.corrected_neighbours = 8; // degree 4 needs 15 coefficients
  ASSERT_EQ(f.Build(), 0);
  bool ok = true;
  ASSERT_EQ(f.s.CorrectedAvailable(&ok), 0);
  EXPECT_FALSE(ok);
  Mat lap = nullptr;
  EXPECT_NE(test::Quietly([&] { return f.s.AssembleLaplacian(LaplacianType::Corrected, &lap); }),
            0);
  MatDestroy(&lap); // the failed assembly has already created the matrix
}

// After a small motion the refilled Laplacian (same pattern) equals a fresh assembly; after a
// larger one the pattern change is reported.
static PetscErrorCode RefillAgainstFresh(LaplacianType type, double amp, bool *changed,
                                         double *diff) {
  SurfaceFixture f;
  f.g = test::Sphere(1500, 2.0, Surface::Smooth, 200);
  f.sp.sigma = test::SigmaFor(f.g); // rho* = 2: no particle without neighbours
  f.sp.laplacian = type;
  CurvatureParams curv;
  Mat lap, fresh;
  PetscFunctionBeginUser;
  f.s.EnableRefill();
  PetscCall(BuildVesicle(PETSC_COMM_SELF, f.g, f.sp.sigma, f.ps, nullptr));
  PetscCall(f.s.Setup(f.ps, f.sp, f.g, &curv));
  PetscCall(f.s.AssembleLaplacian(type, &lap));
  for (PetscInt i = 0; i < f.ps.owned(); ++i)
    f.ps.pos()[i] *= 1.0 + amp * std::sin(0.7 * f.ps.pos()[i].z());
  PetscCall(f.s.Refresh(f.g, &curv, changed));
  *diff = -1;
  if (!*changed) {
    double ref;
    PetscCall(f.s.RefillLaplacian(type, lap));
    PetscCall(f.s.AssembleLaplacian(type, &fresh));
    PetscCall(MatNorm(fresh, NORM_FROBENIUS, &ref));
    PetscCall(MatAXPY(fresh, -1.0, lap, DIFFERENT_NONZERO_PATTERN));
    PetscCall(MatNorm(fresh, NORM_FROBENIUS, diff));
    *diff /= ref;
    PetscCall(MatDestroy(&fresh));
  }
  PetscCall(MatDestroy(&lap));
  PetscFunctionReturn(0);
}

TEST(Operators, RefilledLaplacianEqualsFreshAssembly) {
  for (auto type : {LaplacianType::Seed, LaplacianType::Brookshaw}) {
    bool changed;
    double diff;
    ASSERT_EQ(RefillAgainstFresh(type, 1e-6, &changed, &diff), 0);
    EXPECT_FALSE(changed);
    EXPECT_LT(diff, 1e-13) << LaplacianNames()[(int)type];
    ASSERT_EQ(RefillAgainstFresh(type, 1e-2, &changed, &diff), 0);
    EXPECT_TRUE(changed) << "a 1% motion moves some pair across sigma";
  }
}

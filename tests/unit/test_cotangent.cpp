// The cotangent Laplacian: exact conservation, W-symmetry, negative semi-definiteness with only the
// constants in the null space, and its spectrum against the sphere's -l(l+1)/R^2. Also the
// triangles of the output series' picture (SurfaceTriangles).
#include "spamguv/geometry/triangulation.hpp"
#include "spamguv/operators/spectrum.hpp"
#include "test_util.hpp"

#include <set>

using namespace spamguv;

namespace {

struct CotangentFixture {
  GeometryParams g;
  SpamParams sp;
  ParticleSet ps;
  SpamSurface s;
  Mat lap = nullptr;
  ~CotangentFixture() { MatDestroy(&lap); }
  PetscErrorCode Build(MPI_Comm comm = PETSC_COMM_SELF) {
    PetscFunctionBeginUser;
    sp.sigma = test::SigmaFor(g);
    PetscCall(BuildVesicle(comm, g, sp.sigma, ps, nullptr));
    PetscCall(s.Setup(ps, sp, g, nullptr));
    PetscCall(s.AssembleLaplacian(LaplacianType::Cotangent, &lap));
    PetscFunctionReturn(0);
  }
};

struct Structure {
  double row_sum, weighted_col_sum, asymmetry, min_weight, total_weight;
};

// max |L 1|, max |1^T W L| and max |W L - (W L)^T|, relative to the largest entry of W L
PetscErrorCode Measure(Mat lap, Vec w, Structure *st) {
  Mat k, kt;
  Vec one, out;
  PetscReal big;
  PetscFunctionBeginUser;
  PetscCall(MatDuplicate(lap, MAT_COPY_VALUES, &k));
  PetscCall(MatDiagonalScale(k, w, nullptr));
  PetscCall(MatNorm(k, NORM_MAX, &big));
  PetscCall(MatCreateVecs(lap, &one, &out));
  PetscCall(VecSet(one, 1.0));
  PetscCall(MatMult(lap, one, out));
  PetscCall(VecNorm(out, NORM_INFINITY, &st->row_sum));
  PetscReal lbig;
  PetscCall(MatNorm(lap, NORM_MAX, &lbig));
  st->row_sum /= lbig;
  PetscCall(MatMultTranspose(k, one, out));
  PetscCall(VecNorm(out, NORM_INFINITY, &st->weighted_col_sum));
  st->weighted_col_sum /= big;
  PetscCall(MatTranspose(k, MAT_INITIAL_MATRIX, &kt));
  PetscCall(MatAXPY(kt, -1.0, k, DIFFERENT_NONZERO_PATTERN));
  PetscCall(MatNorm(kt, NORM_MAX, &st->asymmetry));
  st->asymmetry /= big;
  PetscCall(VecMin(w, nullptr, &st->min_weight));
  PetscScalar sum;
  PetscCall(VecSum(w, &sum));
  st->total_weight = PetscRealPart(sum);
  PetscCall(MatDestroy(&k));
  PetscCall(MatDestroy(&kt));
  PetscCall(VecDestroy(&one));
  PetscCall(VecDestroy(&out));
  PetscFunctionReturn(0);
}

void ExpectStructure(CotangentFixture &f, const char *what) {
  Structure st{};
  ASSERT_NE(f.s.lumped_areas(), nullptr);
  ASSERT_EQ(Measure(f.lap, f.s.lumped_areas(), &st), 0);
  EXPECT_LT(st.row_sum, 1e-12) << what;          // L 1 = 0
  EXPECT_LT(st.weighted_col_sum, 1e-12) << what; // 1^T W L = 0
  EXPECT_LT(st.asymmetry, 1e-12) << what;        // W L = (W L)^T
  EXPECT_GT(st.min_weight, 0.0) << what;
  EXPECT_NEAR(st.total_weight, f.g.Area(), 5e-3 * f.g.Area()) << what; // the polyhedron's area
}

} // namespace

TEST(Cotangent, ConservativeAndSymmetricOnJitteredAndAnnealedSpheres) {
  for (Surface surf : {Surface::Raw, Surface::Smooth}) {
    CotangentFixture f;
    f.g = test::Sphere(2000, 2.0, surf, 200);
    ASSERT_EQ(f.Build(), 0);
    ExpectStructure(f, surf == Surface::Raw ? "jittered sphere" : "annealed sphere");
  }
}

TEST(Cotangent, ConservativeAndSymmetricOnThePeriodicPatch) {
  for (double jitter : {0.0, 0.4}) { // the square lattice (every cell cocircular) and jittered
    CotangentFixture f;
    f.g.shape = Shape::Patch;
    f.g.patch_side = 20.0;
    f.g.n_particles = 400;
    f.g.surface = Surface::Raw;
    f.g.anneal_steps = 0;
    f.g.jitter = jitter;
    ASSERT_EQ(f.Build(), 0);
    ExpectStructure(f, jitter == 0 ? "square lattice" : "jittered patch");
    if (jitter == 0) { // on the square lattice the cotangent weights are the five-point stencil
      Vec one, out;
      MatCreateVecs(f.lap, &one, &out);
      VecSet(one, 0.0);
      VecSetValue(one, 210, 1.0, INSERT_VALUES);
      VecAssemblyBegin(one);
      VecAssemblyEnd(one);
      MatMult(f.lap, one, out);
      PetscScalar centre;
      PetscInt idx = 210;
      VecGetValues(out, 1, &idx, &centre);
      PetscInt nnz = 0;
      const PetscScalar *a;
      VecGetArrayRead(out, &a);
      for (PetscInt i = 0; i < 400; ++i)
        nnz += std::abs(a[i]) > 1e-12;
      VecRestoreArrayRead(out, &a);
      EXPECT_EQ(nnz, 5);
      EXPECT_NEAR(PetscRealPart(centre), -4.0, 1e-12); // h = 1
      VecDestroy(&one);
      VecDestroy(&out);
    }
  }
}

// Negative semi-definite with only the constants in the null space; the next eigenvalues are the
// sphere's l = 1, 2, 3 (multiplicities 3, 5, 7) to the accuracy of N = 2000.
TEST(Cotangent, NegativeSemiDefiniteWithConstantNullSpace) {
  CotangentFixture f;
  f.g = test::Sphere(2000, 2.0, Surface::Raw);
  ASSERT_EQ(f.Build(), 0);
  std::vector<double> eig;
  ASSERT_EQ(SurfaceEigenvalues(f.lap, f.s.lumped_areas(), 16, &eig), 0);
  const double r2 = f.g.radius * f.g.radius;
  EXPECT_LT(std::abs(eig[0]) * r2, 1e-9);
  for (int k = 1; k < 16; ++k) {
    const int l = k < 4 ? 1 : k < 9 ? 2 : 3;
    EXPECT_LT(eig[k], 0.0);
    EXPECT_NEAR(-eig[k] * r2, l * (l + 1.0), 0.01 * l * (l + 1.0)) << "eigenvalue " << k;
  }
}

// The triangles of the output series' picture: on the sphere a closed surface of 2N - 4 triangles
// turned outwards, each edge run once in each direction, lowest index first, sorted.
TEST(SurfaceTriangles, ClosedAndTurnedOutwardsOnTheSphere) {
  ParticleSet ps;
  const GeometryParams g = test::Sphere(2000, 2.0, Surface::Raw);
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, test::SigmaFor(g), ps, nullptr), 0);
  std::vector<PetscInt> tri;
  std::string why;
  ASSERT_EQ(SurfaceTriangles(ps, &tri, &why), 0);
  ASSERT_TRUE(why.empty()) << why;
  ASSERT_EQ(tri.size(), 3u * (2 * 2000 - 4));
  std::set<std::pair<PetscInt, PetscInt>> edges;
  for (size_t t = 0; t < tri.size(); t += 3) {
    const Vec3 &a = ps.pos()[tri[t]], &b = ps.pos()[tri[t + 1]], &c = ps.pos()[tri[t + 2]];
    EXPECT_GT((b - a).cross(c - a).dot(a + b + c), 0.0) << "triangle " << t / 3;
    EXPECT_LT(tri[t], std::min(tri[t + 1], tri[t + 2]));
    if (t) {
      EXPECT_TRUE(std::lexicographical_compare(&tri[t - 3], &tri[t], &tri[t], &tri[t + 3]));
    }
    for (int k = 0; k < 3; ++k)
      EXPECT_TRUE(edges.insert({tri[t + k], tri[t + (k + 1) % 3]}).second);
  }
  for (const auto &e : edges)
    EXPECT_TRUE(edges.count({e.second, e.first})) << e.first << "-" << e.second;
}

// On the periodic patch the triangles across the box's edges are left out of the picture; the
// others are turned to +z.
TEST(SurfaceTriangles, PatchWithoutTheWrappedTriangles) {
  ParticleSet ps;
  GeometryParams g;
  g.shape = Shape::Patch;
  g.patch_side = 20.0;
  g.n_particles = 400;
  g.surface = Surface::Raw;
  g.anneal_steps = 0;
  g.jitter = 0.4;
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, 1.0, ps, nullptr), 0);
  std::vector<PetscInt> tri;
  std::string why;
  ASSERT_EQ(SurfaceTriangles(ps, &tri, &why), 0);
  ASSERT_TRUE(why.empty()) << why;
  const size_t m = tri.size() / 3; // 2N on the torus, less a strip along two edges
  EXPECT_LT(m, 2u * 400);
  EXPECT_GT(m, 2u * 400 - 4 * 20 - 8);
  for (size_t t = 0; t < tri.size(); t += 3) {
    const Vec3 &a = ps.pos()[tri[t]], &b = ps.pos()[tri[t + 1]], &c = ps.pos()[tri[t + 2]];
    EXPECT_GT((b - a).cross(c - a).z(), 0.0);
    for (const Vec3 &e : {Vec3(b - a), Vec3(c - b), Vec3(a - c)})
      EXPECT_LT(e.head<2>().norm(), 3.0) << "triangle " << t / 3 << " spans the box";
  }
}

// Two particles in one place: no triangulation, and a reason instead of an error.
TEST(SurfaceTriangles, ReasonInsteadOfAnError) {
  ParticleSet ps;
  const GeometryParams g = test::Sphere(200, 2.0, Surface::Raw);
  ASSERT_EQ(BuildVesicle(PETSC_COMM_SELF, g, test::SigmaFor(g), ps, nullptr), 0);
  ps.pos()[1] = ps.pos()[0];
  std::vector<PetscInt> tri;
  std::string why;
  ASSERT_EQ(SurfaceTriangles(ps, &tri, &why), 0);
  EXPECT_TRUE(tri.empty());
  EXPECT_NE(why.find("not a closed surface"), std::string::npos) << why;
}

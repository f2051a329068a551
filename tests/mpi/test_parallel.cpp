// Run under mpiexec -n 2: every result built on all ranks must equal the serial result built on
// PETSC_COMM_SELF inside the same run (positions bitwise, matrices to 1e-12).
#include "spamguv/io/checkpoint.hpp"
#include "spamguv/operators/operators.hpp"
#include "test_util.hpp"

using namespace spamguv;

// The whole of a parallel matrix as a sequential matrix on rank 0 (nullptr elsewhere).
static PetscErrorCode GatherToZero(Mat a, Mat *seq) {
  PetscMPIInt rank;
  PetscInt m, n;
  IS rows, cols;
  Mat *sub;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(PetscObjectComm((PetscObject)a), &rank));
  PetscCall(MatGetSize(a, &m, &n));
  PetscCall(ISCreateStride(PETSC_COMM_SELF, rank ? 0 : m, 0, 1, &rows));
  PetscCall(ISCreateStride(PETSC_COMM_SELF, rank ? 0 : n, 0, 1, &cols));
  PetscCall(MatCreateSubMatrices(a, 1, &rows, &cols, MAT_INITIAL_MATRIX, &sub));
  *seq = nullptr;
  if (!rank) PetscCall(MatDuplicate(sub[0], MAT_COPY_VALUES, seq));
  PetscCall(MatDestroySubMatrices(1, &sub));
  PetscCall(ISDestroy(&rows));
  PetscCall(ISDestroy(&cols));
  PetscFunctionReturn(0);
}

static PetscErrorCode RelativeDifference(Mat par, Mat ser, double *diff) {
  Mat whole;
  double ref;
  PetscFunctionBeginUser;
  PetscCall(GatherToZero(par, &whole));
  *diff = 0;
  if (whole) {
    PetscCall(MatNorm(ser, NORM_FROBENIUS, &ref));
    PetscCall(MatAXPY(whole, -1.0, ser, DIFFERENT_NONZERO_PATTERN));
    PetscCall(MatNorm(whole, NORM_FROBENIUS, diff));
    *diff /= ref;
    PetscCall(MatDestroy(&whole));
  }
  PetscCallMPI(MPI_Bcast(diff, 1, MPI_DOUBLE, 0, PETSC_COMM_WORLD));
  PetscFunctionReturn(0);
}

struct Pair {
  GeometryParams g;
  SpamParams sp;
  CurvatureParams curv;
  ParticleSet par, ser;
  SpamSurface spar, sser;
  PetscErrorCode Build() {
    PetscFunctionBeginUser;
    PetscCall(BuildVesicle(PETSC_COMM_WORLD, g, sp.sigma, par, nullptr));
    PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sp.sigma, ser, nullptr));
    PetscCall(spar.Setup(par, sp, g, &curv));
    PetscCall(sser.Setup(ser, sp, g, &curv));
    PetscFunctionReturn(0);
  }
};

static PetscErrorCode SamePositions(Pair &p, bool *same) {
  Vec x, x0;
  VecScatter sc;
  PetscFunctionBeginUser;
  PetscCall(p.par.CreateVectorField("x", &x));
  PetscCall(p.par.PositionsToVec(x));
  PetscCall(VecScatterCreateToZero(x, &sc, &x0));
  PetscCall(VecScatterBegin(sc, x, x0, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(sc, x, x0, INSERT_VALUES, SCATTER_FORWARD));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  int ok = 1;
  if (!rank) {
    const PetscScalar *a;
    PetscCall(VecGetArrayRead(x0, &a));
    for (PetscInt i = 0; i < p.ser.owned(); ++i)
      for (int d = 0; d < 3; ++d)
        ok = ok && a[3 * i + d] == p.ser.pos()[i][d];
    PetscCall(VecRestoreArrayRead(x0, &a));
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, PETSC_COMM_WORLD));
  *same = ok;
  PetscCall(VecScatterDestroy(&sc));
  PetscCall(VecDestroy(&x0));
  PetscCall(VecDestroy(&x));
  PetscFunctionReturn(0);
}

// Each Laplacian of types assembled on both sets: the parallel one equals the serial one.
static void ExpectSameLaplacians(Pair &p, const std::vector<LaplacianType> &types) {
  for (auto t : types) {
    Mat a, b;
    double diff = 1;
    ASSERT_EQ(p.spar.AssembleLaplacian(t, &a), 0);
    ASSERT_EQ(p.sser.AssembleLaplacian(t, &b), 0);
    ASSERT_EQ(RelativeDifference(a, b, &diff), 0);
    EXPECT_LT(diff, 1e-12) << LaplacianNames()[(int)t];
    MatDestroy(&a);
    MatDestroy(&b);
  }
}

// The cotangent Laplacian's lumped areas on two ranks equal the serial ones.
static void ExpectSameAreas(Pair &p) {
  ASSERT_NE(p.spar.lumped_areas(), nullptr);
  ASSERT_NE(p.sser.lumped_areas(), nullptr);
  Vec w0;
  VecScatter sc;
  ASSERT_EQ(VecScatterCreateToZero(p.spar.lumped_areas(), &sc, &w0), 0);
  VecScatterBegin(sc, p.spar.lumped_areas(), w0, INSERT_VALUES, SCATTER_FORWARD);
  VecScatterEnd(sc, p.spar.lumped_areas(), w0, INSERT_VALUES, SCATTER_FORWARD);
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  double diff = 0;
  if (!rank) {
    const PetscScalar *a, *b;
    VecGetArrayRead(w0, &a);
    VecGetArrayRead(p.sser.lumped_areas(), &b);
    for (PetscInt i = 0; i < p.ser.owned(); ++i)
      diff = std::max(diff, std::abs(PetscRealPart(a[i] - b[i])) / PetscRealPart(b[i]));
    VecRestoreArrayRead(p.sser.lumped_areas(), &b);
    VecRestoreArrayRead(w0, &a);
  }
  MPI_Bcast(&diff, 1, MPI_DOUBLE, 0, PETSC_COMM_WORLD);
  EXPECT_LT(diff, 1e-12) << "lumped areas of the cotangent Laplacian";
  VecScatterDestroy(&sc);
  VecDestroy(&w0);
}

static void CheckScene(Pair &p) {
  ASSERT_EQ(p.Build(), 0);
  PetscMPIInt size;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  EXPECT_EQ(size, 2) << "run this test under mpiexec -n 2";
  bool same = false;
  ASSERT_EQ(SamePositions(p, &same), 0);
  EXPECT_TRUE(same) << "the vesicle depends on the rank count";
  std::string sum_par, sum_ser;
  ASSERT_EQ(PositionsChecksum(p.par, &sum_par), 0);
  ASSERT_EQ(PositionsChecksum(p.ser, &sum_ser), 0);
  EXPECT_EQ(sum_par, sum_ser)
      << "the checkpoint's checksum of the positions depends on the rank count";
  std::vector<LaplacianType> types = {LaplacianType::Seed, LaplacianType::Brookshaw};
  if (p.sp.laplacian == LaplacianType::Corrected) types.push_back(LaplacianType::Corrected);
  types.push_back(LaplacianType::Cotangent); // last: its lumped areas are compared below
  ExpectSameLaplacians(p, types);
  ExpectSameAreas(p);
  Mat a, b;
  double diff = 1;
  ASSERT_EQ(p.spar.AssembleGradient(&a), 0);
  ASSERT_EQ(p.sser.AssembleGradient(&b), 0);
  ASSERT_EQ(RelativeDifference(a, b, &diff), 0);
  EXPECT_LT(diff, 1e-12) << "gradient";
  MatDestroy(&a);
  MatDestroy(&b);
  const CurvatureReport &rp = p.spar.curvature_report(), &rs = p.sser.curvature_report();
  EXPECT_NEAR(rp.mean_lap_rho, rs.mean_lap_rho, 1e-13);
  EXPECT_NEAR(rp.max_h, rs.max_h, 1e-12);
  EXPECT_NEAR(rp.min_h, rs.min_h, 1e-12);
}

TEST(Parallel, SphereMatchesSerial) {
  Pair p;
  p.g = test::Sphere(0, 2.0, Surface::Smooth, 300);
  p.sp.laplacian = LaplacianType::Corrected;
  CheckScene(p);
}

TEST(Parallel, BandOrderMatchesSerial) {
  Pair p; // 3990 particles in bands of 448: the ranks' split at 1995 falls inside a band
  p.g = test::Sphere(0, 2.0, Surface::Smooth, 300);
  p.g.order = ParticleOrder::Bands;
  CheckScene(p);
  int same = 1, moved = 0; // each rank's particles are the serial run's, by site too
  for (PetscInt k = 0; k < p.par.owned(); ++k) {
    same = same && p.par.site(k) == p.ser.site(p.par.begin() + k);
    moved = moved || p.par.site(k) != p.par.begin() + k;
  }
  MPI_Allreduce(MPI_IN_PLACE, &same, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &moved, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  EXPECT_TRUE(same) << "the sites depend on the rank count";
  EXPECT_TRUE(moved) << "a rank kept the lattice order";
}

TEST(Parallel, RoughSphereMatchesSerial) {
  Pair p;
  p.g = test::Sphere(0, 2.0, Surface::Rough, 300);
  CheckScene(p);
}

TEST(Parallel, PeriodicPatchMatchesSerial) {
  Pair p;
  p.g.shape = Shape::Patch;
  p.g.patch_side = 16.0;
  p.g.anneal_steps = 300;
  p.sp.laplacian = LaplacianType::Corrected;
  CheckScene(p);
}

// Particles are owned by index blocks, not by region: when they move, each rank's ghost layer is
// rebuilt from its particles' new bounding box. A twist about x by up to a quarter turn
// (theta = pi/2 x/R, a shear that keeps the sphere) carries the particles far out of their rank's
// former region (the halves split along z become interleaved) and gives each rank other
// neighbours; the operators refreshed on two ranks must still equal the serial ones.
TEST(Parallel, OperatorsAfterLargeMotionMatchSerial) {
  Pair p;
  p.g = test::Sphere(0, 2.0, Surface::Smooth, 300);
  ASSERT_EQ(p.Build(), 0);
  const PetscInt ghosts_before = p.par.ghosts();
  for (ParticleSet *ps : {&p.par, &p.ser})
    for (PetscInt i = 0; i < ps->owned(); ++i) {
      Vec3 &x = ps->pos()[i];
      const double th = 0.5 * M_PI * x[0] / p.g.radius, c = std::cos(th), sn = std::sin(th);
      x = Vec3(x[0], c * x[1] - sn * x[2], sn * x[1] + c * x[2]);
    }
  bool changed_par = false, changed_ser = false;
  ASSERT_EQ(p.spar.Refresh(p.g, &p.curv, &changed_par), 0);
  ASSERT_EQ(p.sser.Refresh(p.g, &p.curv, &changed_ser), 0);
  std::printf("  ghosts on this rank: %d before the twist, %d after\n", (int)ghosts_before,
              (int)p.par.ghosts());
  EXPECT_NE(ghosts_before, p.par.ghosts()) << "the twist should change the ghost layer";
  bool same = false;
  ASSERT_EQ(SamePositions(p, &same), 0);
  EXPECT_TRUE(same);
  ExpectSameLaplacians(p, {LaplacianType::Seed, LaplacianType::Brookshaw});
  const CurvatureReport &rp = p.spar.curvature_report(), &rs = p.sser.curvature_report();
  EXPECT_NEAR(rp.max_h, rs.max_h, 1e-12);
  EXPECT_NEAR(rp.min_h, rs.min_h, 1e-12);
}

#include "spamguv/physics/initial.hpp"
#include "spamguv/timestepping/composition.hpp"

// CH and LG on two ranks against one: fixed steps, so both runs take the same steps; the states
// agree to the linear solver's tolerance.
static PetscErrorCode EvolveOn(MPI_Comm comm, Dynamics dyn, Vec *out_x0) {
  GeometryParams g = test::Sphere(600, 2.0, Surface::Rough, 100);
  g.bumps = 20;
  SpamParams sp;
  sp.sigma = test::SigmaFor(g);
  CurvatureParams curv;
  FreeEnergyParams fe;
  CompositionParams comp;
  comp.dynamics = dyn;
  comp.solver.newton_tol =
      0.0; // solves converged far below the comparison, so that the preconditioner,
           // whose AMG smoother differs with the rank count, does not show
  ParticleSet ps;
  SpamSurface s;
  CompositionProblem problem;
  Mat lap;
  Vec phi;
  TS ts;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(comm, g, sp.sigma, ps, nullptr));
  PetscCall(s.Setup(ps, sp, g, &curv));
  PetscCall(s.AssembleLaplacian(sp.laplacian, &lap));
  PetscCall(problem.Setup(s, lap, s.curvature(), fe, comp, g.Area()));
  PetscCall(ps.CreateField("phi", &phi));
  PetscCall(SetInitialComposition(ps, InitialParams{}, phi));
  PetscCall(problem.CreateTS(phi, &ts));
  {
    SNES snes;
    KSP ksp;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESSetTolerances(snes, 1e-50, 1e-9, 1e-50, 50, PETSC_DEFAULT));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(KSPSetTolerances(ksp, 1e-11, 1e-50, PETSC_DEFAULT, 1000));
  }
  PetscCall(TSSetTimeStep(ts, 0.05));
  PetscCall(TSSetMaxTime(ts, 5.0));
  TSAdapt adapt;
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(TSAdaptSetType(adapt, TSADAPTNONE));
  PetscCall(TSSolve(ts, phi));
  VecScatter sc;
  PetscCall(VecScatterCreateToZero(phi, &sc, out_x0));
  PetscCall(VecScatterBegin(sc, phi, *out_x0, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(sc, phi, *out_x0, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterDestroy(&sc));
  PetscCall(TSDestroy(&ts));
  PetscCall(VecDestroy(&phi));
  PetscCall(MatDestroy(&lap));
  PetscFunctionReturn(0);
}

// ||ser - par|| / ||ser|| of the states gathered on rank 0 (ser is overwritten), on every rank.
static double DifferenceOnZero(Vec ser, Vec par) {
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  double diff = 0, ref = 1;
  if (!rank) {
    VecNorm(ser, NORM_2, &ref);
    VecAXPY(ser, -1.0, par);
    VecNorm(ser, NORM_2, &diff);
  }
  MPI_Bcast(&diff, 1, MPI_DOUBLE, 0, PETSC_COMM_WORLD);
  MPI_Bcast(&ref, 1, MPI_DOUBLE, 0, PETSC_COMM_WORLD);
  return diff / ref;
}

TEST(Parallel, CompositionDynamicsMatchSerial) {
  for (auto dyn : {Dynamics::CahnHilliard, Dynamics::LandauGinzburg}) {
    Vec par, ser;
    ASSERT_EQ(EvolveOn(PETSC_COMM_WORLD, dyn, &par), 0);
    ASSERT_EQ(EvolveOn(PETSC_COMM_SELF, dyn, &ser), 0);
    EXPECT_LT(DifferenceOnZero(ser, par), 1e-8) << (dyn == Dynamics::CahnHilliard ? "CH" : "LG");
    VecDestroy(&par);
    VecDestroy(&ser);
  }
}

// Run under mpiexec -n 2: the membrane pushed by the probes on two ranks against the same membrane
// built on PETSC_COMM_SELF inside the run (positions to 1e-12 um).
#include "membrane_fixture.hpp"

using namespace spamguv;
using namespace spamguv::test;

// Largest |x_par - x_ser| over all particles, on every rank.
static PetscErrorCode PositionDifference(const ParticleSet &par, const ParticleSet &ser,
                                         double *diff) {
  Vec x, x0;
  VecScatter sc;
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCall(par.CreateVectorField("x", &x));
  PetscCall(par.PositionsToVec(x));
  PetscCall(VecScatterCreateToZero(x, &sc, &x0));
  PetscCall(VecScatterBegin(sc, x, x0, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(sc, x, x0, INSERT_VALUES, SCATTER_FORWARD));
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  *diff = 0.0;
  if (!rank) {
    const PetscScalar *a;
    PetscCall(VecGetArrayRead(x0, &a));
    for (PetscInt i = 0; i < ser.owned(); ++i)
      for (int d = 0; d < 3; ++d)
        *diff = std::max(*diff, std::abs(a[3 * i + d] - ser.pos()[i][d]));
    PetscCall(VecRestoreArrayRead(x0, &a));
  }
  PetscCallMPI(MPI_Bcast(diff, 1, MPI_DOUBLE, 0, PETSC_COMM_WORLD));
  PetscCall(VecScatterDestroy(&sc));
  PetscCall(VecDestroy(&x0));
  PetscCall(VecDestroy(&x));
  PetscFunctionReturn(0);
}

static PetscErrorCode PushBoth(MembraneFixture &f, MPI_Comm comm, double *radius) {
  PetscFunctionBeginUser;
  f.ProbedSphere(1200, 1.0, 4.0, 0.5);
  PetscCall(f.Build(comm));
  bool moved;
  for (int k = 0; k < 6; ++k)
    PetscCall(f.mem.Advance(k, k + 1.0, &moved));
  PetscCall(f.mem.MeanRadius(radius));
  PetscFunctionReturn(0);
}

TEST(ParallelMembrane, ProbedMembraneMatchesSerial) {
  MembraneFixture par, ser;
  double rp, rs, diff;
  ASSERT_EQ(PushBoth(par, PETSC_COMM_WORLD, &rp), 0);
  ASSERT_EQ(PushBoth(ser, PETSC_COMM_SELF, &rs), 0);
  ASSERT_EQ(PositionDifference(par.ps, ser.ps, &diff), 0);
  PetscPrintf(PETSC_COMM_WORLD,
              "  largest position difference 1 vs 2 ranks %.2e um; mean radius %.6f vs %.6f um\n",
              diff, rs, rp);
  EXPECT_LT(diff, 1e-12);
  EXPECT_NEAR(rp, rs, 1e-12);
  EXPECT_EQ(par.mem.counters().substeps, ser.mem.counters().substeps);
}

// Run under mpiexec -n 2: the vesicle cache on two ranks. A file written by two ranks or by one
// gives each rank bitwise the particles and the ownership of an anneal on two ranks.
#include "cache_fixture.hpp"

using namespace spamguv;
using namespace spamguv::test;

// The test's verdict on rank 0 on every rank.
static bool OnAll(bool ok) {
  int mine = ok, all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_LAND, PETSC_COMM_WORLD);
  return all;
}

TEST(ParallelCache, TwoRanksReadTheirAnnealBitwise) {
  TempDir dir(PETSC_COMM_WORLD);
  ASSERT_FALSE(dir.path().empty());
  const GeometryParams g = RoughBandedSphere(600, dir.path());
  ThreeBuilds b;
  ASSERT_EQ(BuildThreeTimes(PETSC_COMM_WORLD, g, SigmaFor(g), &b), 0);
  EXPECT_EQ(b.counts.stored, 1);
  EXPECT_EQ(b.counts.hits, 1);
  EXPECT_TRUE(OnAll(SameParticles(b.annealed, b.first)));
  EXPECT_TRUE(OnAll(SameParticles(b.annealed, b.second))) << "the particles read differ";
  EXPECT_TRUE(OnAll(SameReport(b.annealed.report, b.second.report)));
}

// Rank 0 alone anneals and stores; then both ranks read that file and hold what an anneal on
// two ranks gives them.
TEST(ParallelCache, FileOfOneRankServesTwo) {
  TempDir dir(PETSC_COMM_WORLD);
  ASSERT_FALSE(dir.path().empty());
  GeometryParams g = test::Sphere(600, 2.0, Surface::Smooth, 200);
  g.cache = dir.path();
  const double sigma = SigmaFor(g);
  GeometryParams plain = g;
  plain.cache.clear();
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  VesicleRecord serial, annealed, read;
  const PetscErrorCode ierr = rank ? 0 : BuildAndRecord(PETSC_COMM_SELF, g, sigma, &serial);
  EXPECT_EQ(ierr, 0);
  MPI_Barrier(PETSC_COMM_WORLD);
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_WORLD, plain, sigma, &annealed), 0);
  const VesicleCacheCounters before = VesicleCacheStats();
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_WORLD, g, sigma, &read), 0);
  EXPECT_EQ(VesicleCacheStats().hits - before.hits, 1) << "the file of one rank was not read";
  EXPECT_LT(read.end - read.begin, 600) << "run this test under mpiexec -n 2";
  EXPECT_TRUE(OnAll(SameParticles(annealed, read)));
  EXPECT_EQ(read.report.steps, g.anneal_steps);
}

#include "spamguv/core/common.hpp"
#include "spamguv/particles/particles.hpp"

#include <gtest/gtest.h>

using namespace spamguv;

TEST(Random, CounterBasedAndUniform) {
  EXPECT_EQ(Hash64(1, 2, 3), Hash64(1, 2, 3));
  EXPECT_NE(Hash64(1, 2, 3), Hash64(2, 2, 3));
  EXPECT_NE(Hash64(1, 2, 3), Hash64(1, 3, 3));
  double mean = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double u = Uniform01(7, 1, i);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    mean += u / n;
  }
  EXPECT_NEAR(mean, 0.5, 5e-3); // 5 standard deviations of the mean
}

static PetscErrorCode GatherRoundTrip(bool *ok) {
  ParticleSet ps;
  PetscFunctionBeginUser;
  PetscCall(ps.Create(PETSC_COMM_WORLD, 50, 1.0, Periodicity{}));
  for (PetscInt i = 0; i < ps.owned(); ++i)
    ps.pos()[i] = Vec3(ps.begin() + i, 0.0, 0.0);
  PetscCall(
      ps.BuildGhostLayer(1e9)); // a halo that reaches everything: every other particle is a ghost
  Vec f;
  PetscCall(ps.CreateField("f", &f));
  PetscScalar *a;
  PetscCall(VecGetArray(f, &a));
  for (PetscInt i = 0; i < ps.owned(); ++i)
    a[i] = 10.0 * (ps.begin() + i);
  PetscCall(VecRestoreArray(f, &a));
  std::vector<double> loc;
  PetscCall(ps.GatherScalar(f, loc));
  *ok = ps.local() == 50;
  for (PetscInt k = 0; k < ps.local(); ++k)
    *ok = *ok && loc[k] == 10.0 * ps.gid(k) && ps.pos()[k].x() == ps.gid(k);
  PetscCall(VecDestroy(&f));
  PetscFunctionReturn(0);
}

TEST(ParticleSet, GhostsCarryOwnersValues) {
  bool ok = false;
  ASSERT_EQ(GatherRoundTrip(&ok), 0);
  EXPECT_TRUE(ok);
}

TEST(ParticleSet, MinimumImageOnThePatch) {
  ParticleSet ps;
  ASSERT_EQ(ps.Create(PETSC_COMM_SELF, 10, 1.0, Periodicity{true, 10.0, 8.0}), 0);
  const Vec3 d = ps.Separation(Vec3(0.5, 7.5, 0), Vec3(9.5, 0.5, 0));
  EXPECT_NEAR(d.x(), -1.0, 1e-14);
  EXPECT_NEAR(d.y(), 1.0, 1e-14);
}

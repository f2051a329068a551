#include "spamguv/geometry/geometry.hpp"
#include "spamguv/particles/neighbours.hpp"
#include "test_util.hpp"

#include <set>

using namespace spamguv;

// Compares the cell-list result with an O(N^2) search over all local particles.
static PetscErrorCode CompareWithBruteForce(const GeometryParams &g, double sigma,
                                            PetscInt *mismatches) {
  ParticleSet ps;
  NeighbourList nl;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(PETSC_COMM_SELF, g, sigma, ps, nullptr));
  PetscCall(nl.Build(ps, sigma, 0.2 * sigma));
  *mismatches = 0;
  const double reach = nl.reach();
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    std::set<PetscInt> brute, cell(nl.begin(i), nl.end(i));
    for (PetscInt j = 0; j < ps.local(); ++j)
      if (j != i && ps.Separation(ps.pos()[i], ps.pos()[j]).norm() < reach) brute.insert(j);
    if (brute != cell) ++*mismatches;
    for (const PetscInt *j = nl.begin(i); j + 1 < nl.end(i); ++j)
      if (ps.gid(*j) >= ps.gid(*(j + 1))) ++*mismatches; // rows sorted by global index
  }
  PetscFunctionReturn(0);
}

TEST(NeighbourList, MatchesBruteForceOnSphere) {
  PetscInt bad = -1;
  ASSERT_EQ(CompareWithBruteForce(test::Sphere(1500, 2.0, Surface::Raw), 1.0, &bad), 0);
  EXPECT_EQ(bad, 0);
}

TEST(NeighbourList, MatchesBruteForceOnPeriodicPatch) {
  GeometryParams g;
  g.shape = Shape::Patch;
  g.patch_side = 12.0;
  g.surface = Surface::Raw;
  g.anneal_steps = 0;
  PetscInt bad = -1;
  ASSERT_EQ(CompareWithBruteForce(g, 1.0, &bad), 0);
  EXPECT_EQ(bad, 0);
}

static PetscErrorCode SkinLogic(bool *before, bool *after) {
  ParticleSet ps;
  NeighbourList nl;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(PETSC_COMM_SELF, test::Sphere(500, 2.0, Surface::Raw), 1.0, ps, nullptr));
  PetscCall(nl.Build(ps, 1.0, 0.4));
  ps.pos()[3] += Vec3(0.19, 0, 0);
  PetscCall(nl.NeedsRebuild(ps, before));
  ps.pos()[3] += Vec3(0.02, 0, 0);
  PetscCall(nl.NeedsRebuild(ps, after));
  PetscFunctionReturn(0);
}

TEST(NeighbourList, RebuildsOnlyPastHalfTheSkin) {
  bool before = true, after = false;
  ASSERT_EQ(SkinLogic(&before, &after), 0);
  EXPECT_FALSE(before);
  EXPECT_TRUE(after);
}

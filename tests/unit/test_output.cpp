#include "spamguv/checkpoint.hpp"
#include "test_util.hpp"

#include <cmath>

using namespace spamguv;

TEST(Output, XdmfBesideTheSeries) {
  EXPECT_EQ(XdmfPath("run.h5"), "run.xmf");
  EXPECT_EQ(XdmfPath("dir/run.hdf5"), "dir/run.xmf");
  EXPECT_EQ(XdmfPath("run"), "run.xmf");
  EXPECT_EQ(XdmfPath(".h5"), ".h5.xmf");
}

TEST(Output, ScheduleGoesToTheNextMultiple) {
  Schedule s;
  s.interval = 10.0;
  s.Advance(0.0);
  EXPECT_EQ(s.next, 10.0);
  s.Advance(9.99999999999); // within round-off of a multiple: that multiple is done
  EXPECT_EQ(s.next, 20.0);
  s.Advance(25.3);
  EXPECT_EQ(s.next, 30.0);
}

static PetscErrorCode Checksums(std::string *a, std::string *b, std::string *c) {
  ParticleSet ps;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(PETSC_COMM_SELF, test::Sphere(200, 2.0, Surface::Raw), 1.0, ps, nullptr));
  PetscCall(PositionsChecksum(ps, a));
  ps.pos()[7].y() = std::nextafter(ps.pos()[7].y(), 1e9); // one unit in the last place
  PetscCall(PositionsChecksum(ps, b));
  std::swap(ps.pos()[3], ps.pos()[4]);
  PetscCall(PositionsChecksum(ps, c));
  PetscFunctionReturn(0);
}

TEST(Checkpoint, ChecksumSeesEveryBitAndTheOrder) {
  std::string a, b, c;
  ASSERT_EQ(Checksums(&a, &b, &c), 0);
  EXPECT_EQ(a.size(), 16u);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
}

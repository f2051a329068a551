#include "cache_fixture.hpp"
#include "spamguv/io/checkpoint.hpp"
#include "test_util.hpp"

#include <cmath>
#include <fstream>
#include <iterator>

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

// A series whose surface cannot be triangulated shows the particles as points (and says so once);
// on a moving membrane whose triangles can be made at the next output, that grid is triangles.
static PetscErrorCode PointsThenTriangles(const std::string &dir, std::string *xmf) {
  TS ts;
  Vec x, phi;
  PetscFunctionBeginUser;
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, 12, &x)); // a tetrahedron
  PetscCall(VecSetBlockSize(x, 3));
  PetscCall(PetscObjectSetName((PetscObject)x, "position"));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, 4, &phi));
  PetscCall(PetscObjectSetName((PetscObject)phi, "phi"));
  PetscCall(VecSet(x, 1.0));
  PetscCall(VecSet(phi, 0.5));
  OutputParams op;
  op.file = dir + "/series.h5";
  op.interval = 1.0;
  {
    OutputSeries out(op, Provenance());
    out.AddField(x, true);
    out.AddField(phi, true);
    int calls = 0;
    out.SetSurface(
        [&](std::vector<PetscInt> *tri, std::string *why) {
          if (calls++ == 0)
            *why = "no surface yet";
          else
            *tri = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
          return PetscErrorCode(0);
        },
        true);
    PetscCall(TSCreate(PETSC_COMM_SELF, &ts));
    PetscCall(out.Attach(
        ts, [](Vec) { return PetscErrorCode(0); }, nullptr, 0.0));
    PetscCall(OutputSeries::Callback(ts, 0, 0.0, phi, &out));
    PetscCall(OutputSeries::Callback(ts, 1, 1.0, phi, &out));
    PetscCall(TSDestroy(&ts));
  }
  std::ifstream in(XdmfPath(op.file));
  *xmf = std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  PetscCall(VecDestroy(&x));
  PetscCall(VecDestroy(&phi));
  PetscFunctionReturn(0);
}

TEST(Output, PointsWhereNoTriangulationThenTriangles) {
  test::TempDir dir(PETSC_COMM_SELF);
  std::string xmf;
  ASSERT_EQ(PointsThenTriangles(dir.path(), &xmf), 0);
  const size_t points = xmf.find("TopologyType=\"Polyvertex\" NumberOfElements=\"4\"");
  const size_t triangles = xmf.find("TopologyType=\"Triangle\" NumberOfElements=\"4\"");
  ASSERT_NE(points, std::string::npos) << xmf;
  ASSERT_NE(triangles, std::string::npos) << xmf;
  EXPECT_LT(points, triangles); // the first output's grid, then the second's
  EXPECT_NE(xmf.find("series.h5:/static/connectivity"), std::string::npos);
  EXPECT_NE(xmf.find("series.h5:/fields/triangles_1"), std::string::npos);
  EXPECT_NE(xmf.find("<!-- output 1 -->"), std::string::npos); // the reader's key of a moving grid
}

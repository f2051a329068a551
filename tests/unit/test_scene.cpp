#include "spamguv/app/scene.hpp"
#include "test_util.hpp"

#include <cstdio>
#include <fstream>

using namespace spamguv;

static std::string Write(const std::string &name, const std::string &text) {
  const std::string path = std::string(P_tmpdir) + "/spamguv_test_" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(OptionsFile, IncludesCommentsAndOverrides) {
  Write("part.opts", "-geom_radius 10 # a part\n-spam_sigma 2\n");
  const std::string top =
      Write("top.opts", "# scene\ninclude spamguv_test_part.opts\n\n-spam_sigma 0.5\n-flag\n");
  std::vector<std::pair<std::string, std::string>> e;
  ASSERT_EQ(ParseOptionsFile(PETSC_COMM_SELF, top, e), 0);
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0], std::make_pair(std::string("-geom_radius"), std::string("10")));
  EXPECT_EQ(e[2], std::make_pair(std::string("-spam_sigma"), std::string("0.5")));
  EXPECT_EQ(e[3], std::make_pair(std::string("-flag"), std::string("")));
}

TEST(OptionsFile, MalformedLinesFailWithFileAndLine) {
  std::vector<std::pair<std::string, std::string>> e;
  const std::string bad = Write("bad.opts", "-a 1\ngeom_radius 3\n");
  EXPECT_NE(test::Quietly([&] { return ParseOptionsFile(PETSC_COMM_SELF, bad, e); }), 0);
  const std::string bin = Write("bin.opts", std::string("-a 1\n\x01\x02\xff", 8));
  EXPECT_NE(test::Quietly([&] { return ParseOptionsFile(PETSC_COMM_SELF, bin, e); }), 0);
  const std::string loop = Write("loop.opts", "include spamguv_test_loop.opts\n");
  EXPECT_NE(test::Quietly([&] { return ParseOptionsFile(PETSC_COMM_SELF, loop, e); }), 0);
  EXPECT_NE(
      test::Quietly([&] { return ParseOptionsFile(PETSC_COMM_SELF, "/nonexistent/x.opts", e); }),
      0);
}

TEST(Scenes, EveryRegisteredSceneHasAFile) {
  for (const auto &s : SceneRegistry()) {
    std::vector<std::pair<std::string, std::string>> e;
    EXPECT_EQ(ParseOptionsFile(PETSC_COMM_SELF,
                               std::string(SPAMGUV_SOURCE_DIR) + "/options/" + s.name + ".opts", e),
              0)
        << s.name;
    EXPECT_FALSE(e.empty()) << s.name;
  }
}

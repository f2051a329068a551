#include "spamguv/app/scene.hpp"
#include "spamguv/core/option_defaults.hpp"
#include "test_util.hpp"

#include <cstdio>
#include <filesystem>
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

// A solver's defaults (options/defaults/*.opts) go in under its prefix only where nothing is set,
// with the file's values, and come out again without touching what the user set.
TEST(OptionDefaults, PushSetsOnlyWhatIsUnsetAndPopRemovesIt) {
  std::vector<std::pair<std::string, std::string>> e;
  ASSERT_EQ(ParseOptionsFile(PETSC_COMM_SELF,
                             std::string(SPAMGUV_SOURCE_DIR) + "/options/defaults/ch-hessian.opts",
                             e),
            0);
  ASSERT_GE(e.size(), 2u);
  const std::string user = "-test_defaults_" + e[0].first.substr(1);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, user.c_str(), "7"), 0);
  PushedOptions pushed;
  ASSERT_EQ(PushOptionDefaults(PETSC_COMM_SELF, "ch-hessian", "test_defaults_", &pushed), 0);
  ASSERT_EQ(pushed.size(), e.size() - 1);
  char value[64];
  PetscBool set;
  for (size_t k = 1; k < e.size(); ++k) {
    const std::string name = "-test_defaults_" + e[k].first.substr(1);
    EXPECT_EQ(pushed[k - 1], name);
    ASSERT_EQ(PetscOptionsGetString(nullptr, nullptr, name.c_str(), value, sizeof(value), &set), 0);
    EXPECT_TRUE(set) << name;
    EXPECT_EQ(std::string(value), e[k].second) << name;
  }
  ASSERT_EQ(PopOptionDefaults(&pushed), 0);
  EXPECT_TRUE(pushed.empty());
  for (size_t k = 1; k < e.size(); ++k) {
    const std::string name = "-test_defaults_" + e[k].first.substr(1);
    ASSERT_EQ(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set), 0);
    EXPECT_FALSE(set) << name;
  }
  ASSERT_EQ(PetscOptionsGetString(nullptr, nullptr, user.c_str(), value, sizeof(value), &set), 0);
  EXPECT_EQ(std::string(value), "7"); // the user's value is kept
  ASSERT_EQ(PetscOptionsClearValue(nullptr, user.c_str()), 0);
  EXPECT_NE(test::Quietly([&] {
              return PushOptionDefaults(PETSC_COMM_SELF, "no-such-solver", nullptr, &pushed);
            }),
            0);
}

// Every file in options/defaults is compiled in and holds only '-option [value]' lines.
TEST(OptionDefaults, EveryFileIsCompiledInAndWellFormed) {
  int files = 0;
  for (const auto &f :
       std::filesystem::directory_iterator(std::string(SPAMGUV_SOURCE_DIR) + "/options/defaults")) {
    if (f.path().extension() != ".opts") continue;
    const std::string name = f.path().stem().string();
    std::vector<std::pair<std::string, std::string>> e;
    ASSERT_EQ(ParseOptionsFile(PETSC_COMM_SELF, f.path().string(), e), 0) << name;
    PushedOptions pushed;
    ASSERT_EQ(PushOptionDefaults(PETSC_COMM_SELF, name, "test_every_", &pushed), 0) << name;
    EXPECT_EQ(pushed.size(), e.size()) << name;
    ASSERT_EQ(PopOptionDefaults(&pushed), 0);
    ++files;
  }
  EXPECT_GE(files, 5); // ch-krylov, surface-amg, ch-factor-large, ch-factor-small, ch-hessian
}

#include "cache_fixture.hpp"

#include <hdf5.h>

#include <cstdlib>
#include <fstream>
#include <functional>

using namespace spamguv;
using namespace spamguv::test;

// A small annealed sphere (N = 400) that uses the cache in dir.
static GeometryParams SmallVesicle(const std::string &dir) {
  GeometryParams g = test::Sphere(400, 2.0, Surface::Smooth, 200);
  g.cache = dir;
  return g;
}

// The first build anneals and stores, the second reads: bitwise the particles, sites and report
// of an anneal without the cache, in the lattice order and in the band order with bumps.
TEST(VesicleCache, SecondBuildReadsTheAnnealBitwise) {
  TempDir dir(PETSC_COMM_SELF);
  ASSERT_FALSE(dir.path().empty());
  for (const GeometryParams &g : {SmallVesicle(dir.path()), RoughBandedSphere(400, dir.path())}) {
    ThreeBuilds b;
    ASSERT_EQ(BuildThreeTimes(PETSC_COMM_SELF, g, SigmaFor(g), &b), 0);
    EXPECT_EQ(b.counts.misses, 1);
    EXPECT_EQ(b.counts.stored, 1);
    EXPECT_EQ(b.counts.hits, 1) << "the second build did not read the cache";
    EXPECT_EQ(b.counts.rejected, 0);
    EXPECT_TRUE(std::filesystem::exists(VesicleCacheFile(g, SigmaFor(g))));
    EXPECT_TRUE(SameParticles(b.annealed, b.first));
    EXPECT_TRUE(SameParticles(b.annealed, b.second))
        << "the particles read differ from the anneal's";
    EXPECT_TRUE(SameReport(b.annealed.report, b.second.report));
    EXPECT_EQ(b.second.report.steps, g.anneal_steps);
    if (g.order == ParticleOrder::Bands) {
      PetscInt moved = 0;
      for (PetscInt i = 0; i < (PetscInt)b.second.sites.size(); ++i)
        moved += b.second.sites[i] != i;
      EXPECT_GT(moved, 0) << "the band order should permute the sites";
    }
  }
  // no file for a vesicle without an anneal
  GeometryParams raw = test::Sphere(400, 2.0, Surface::Raw);
  raw.cache = dir.path();
  EXPECT_FALSE(VesicleCacheApplies(raw, 1.0));
  const VesicleCacheCounters before = VesicleCacheStats();
  VesicleRecord r;
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, raw, SigmaFor(raw), &r), 0);
  const VesicleCacheCounters d = CountsSince(before);
  EXPECT_EQ(d.misses + d.hits + d.stored, 0);
}

// Offset in the file of the first byte of the dataset positions (contiguous storage).
static haddr_t PositionsOffset(const std::string &file) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, "positions", H5P_DEFAULT);
  const haddr_t at = H5Dget_offset(d);
  H5Dclose(d);
  H5Fclose(f);
  return at;
}

static void FlipByte(const std::string &file, std::uint64_t at) {
  std::fstream s(file, std::ios::in | std::ios::out | std::ios::binary);
  s.seekg((std::streamoff)at);
  const int c = s.get();
  s.seekp((std::streamoff)at);
  s.put((char)(c ^ 0x10));
}

// A file with one flipped byte, a truncated one and one that is not HDF5 are each found out,
// annealed again and replaced by a good file, which the next build reads.
TEST(VesicleCache, DamagedFileIsDetectedAndReplaced) {
  TempDir dir(PETSC_COMM_SELF);
  const GeometryParams g = SmallVesicle(dir.path());
  const double sigma = SigmaFor(g);
  GeometryParams plain = g;
  plain.cache.clear();
  VesicleRecord annealed, stored;
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, plain, sigma, &annealed), 0);
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, g, sigma, &stored), 0);
  const std::string file = VesicleCacheFile(g, sigma);
  ASSERT_TRUE(std::filesystem::exists(file));
  const haddr_t at = PositionsOffset(file);
  ASSERT_NE(at, HADDR_UNDEF);
  const std::vector<std::function<void()>> damages = {
      [&] { FlipByte(file, at + 3 * sizeof(double) * 200 + 5); }, // one coordinate of particle 200
      [&] { std::filesystem::resize_file(file, std::filesystem::file_size(file) / 2); },
      [&] { std::ofstream(file, std::ios::trunc) << "not a vesicle\n"; }};
  for (size_t k = 0; k < damages.size(); ++k) {
    damages[k]();
    VesicleRecord rebuilt, read;
    VesicleCacheCounters before = VesicleCacheStats();
    ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, g, sigma, &rebuilt), 0);
    VesicleCacheCounters d = CountsSince(before);
    EXPECT_EQ(d.rejected, 1) << "damage " << k << " was not detected";
    EXPECT_EQ(d.hits, 0);
    EXPECT_EQ(d.stored, 1) << "damage " << k << ": the file was not replaced";
    EXPECT_TRUE(SameParticles(annealed, rebuilt));
    before = VesicleCacheStats();
    ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, g, sigma, &read), 0);
    d = CountsSince(before);
    EXPECT_EQ(d.hits, 1) << "damage " << k << ": the replaced file was not read";
    EXPECT_TRUE(SameParticles(annealed, read));
    EXPECT_TRUE(SameReport(annealed.report, read.report));
  }
  // only the file itself is left: no temporary files
  size_t files = 0;
  for (const auto &e : std::filesystem::directory_iterator(dir.path()))
    files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

// Reads the geometry options the way a run does, with these command-line options.
static PetscErrorCode
GeometryFromOptions(const std::vector<std::pair<const char *, std::string>> &opts,
                    GeometryParams *g) {
  PetscFunctionBeginUser;
  for (const auto &[name, value] : opts)
    PetscCall(PetscOptionsSetValue(nullptr, name, value.c_str()));
  *g = GeometryParams{};
  PetscCall(g->SetFromOptions(PETSC_COMM_SELF));
  for (const auto &o : opts)
    PetscCall(PetscOptionsClearValue(nullptr, o.first));
  PetscFunctionReturn(0);
}

// -geom_seed 2 misses the file of seed 1 and gets its own; back at seed 1 the first file is read.
TEST(VesicleCache, AnotherSeedMisses) {
  TempDir dir(PETSC_COMM_SELF);
  std::vector<std::pair<const char *, std::string>> opts = {
      {"-geom_cache", dir.path()}, {"-geom_n", "400"}, {"-geom_anneal_steps", "100"}};
  GeometryParams g1, g2;
  ASSERT_EQ(GeometryFromOptions(opts, &g1), 0);
  EXPECT_EQ(g1.cache, dir.path());
  opts.push_back({"-geom_seed", "2"});
  ASSERT_EQ(GeometryFromOptions(opts, &g2), 0);
  EXPECT_EQ(g2.seed, 2);
  const double sigma = SigmaFor(g1);
  EXPECT_NE(VesicleCacheFile(g1, sigma), VesicleCacheFile(g2, sigma));
  VesicleRecord a, b, c;
  VesicleCacheCounters before = VesicleCacheStats();
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, g1, sigma, &a), 0);
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, g2, sigma, &b), 0);
  VesicleCacheCounters d = CountsSince(before);
  EXPECT_EQ(d.misses, 2);
  EXPECT_EQ(d.hits, 0) << "-geom_seed 2 read the vesicle of seed 1";
  EXPECT_EQ(d.stored, 2);
  EXPECT_FALSE(SameParticles(a, b));
  before = VesicleCacheStats();
  ASSERT_EQ(BuildAndRecord(PETSC_COMM_SELF, g1, sigma, &c), 0);
  d = CountsSince(before);
  EXPECT_EQ(d.hits, 1);
  EXPECT_TRUE(SameParticles(a, c));
  // another sigma, by one unit in the last place, is another vesicle too
  EXPECT_NE(VesicleCacheFile(g1, sigma), VesicleCacheFile(g1, std::nextafter(sigma, 2.0)));
}

// Each field that shapes the particles changes exactly its own line of the key text; the
// directory does not.
TEST(VesicleCache, KeyHoldsEveryField) {
  using Change = std::function<void(GeometryParams &)>;
  const std::vector<std::pair<std::string, Change>> changes = {
      {"shape", [](GeometryParams &q) { q.shape = Shape::Ellipsoid; }},
      {"radius", [](GeometryParams &q) { q.radius = std::nextafter(q.radius, 20.0); }},
      {"axes", [](GeometryParams &q) { q.axes[2] = 9.5; }},
      {"patch_side", [](GeometryParams &q) { q.patch_side = 30.0; }},
      {"rho_star", [](GeometryParams &q) { q.rho_star = 2.5; }},
      {"n_particles", [](GeometryParams &q) { q.n_particles = 1000; }},
      {"seed", [](GeometryParams &q) { q.seed = 2; }},
      {"jitter", [](GeometryParams &q) { q.jitter = 0.5; }},
      {"surface", [](GeometryParams &q) { q.surface = Surface::Rough; }},
      {"order", [](GeometryParams &q) { q.order = ParticleOrder::Bands; }},
      {"band_rows", [](GeometryParams &q) { q.band_rows = 2.0; }},
      {"anneal_a", [](GeometryParams &q) { q.anneal_a = 4.0; }},
      {"anneal_steps", [](GeometryParams &q) { q.anneal_steps = 2999; }},
      {"anneal_cfl", [](GeometryParams &q) { q.anneal_cfl = 0.04; }},
      {"anneal_damping", [](GeometryParams &q) { q.anneal_damping = 1.0; }},
      {"constraint_tol", [](GeometryParams &q) { q.constraint_tol = 2e-9; }},
      {"bumps", [](GeometryParams &q) { q.bumps = 3; }},
      {"bump_amplitude", [](GeometryParams &q) { q.bump_amplitude = 0.2; }},
      {"bump_width", [](GeometryParams &q) { q.bump_width = 1.0; }}};
  const GeometryParams g;
  const std::string base = VesicleCacheKeyText(g, 1.0);
  auto lines = [](const std::string &t) {
    std::vector<std::string> v;
    for (size_t a = 0, b; (b = t.find('\n', a)) != std::string::npos; a = b + 1)
      v.push_back(t.substr(a, b - a));
    return v;
  };
  const std::vector<std::string> ref = lines(base);
  EXPECT_EQ(ref[0], "spamguv_vesicle_cache " + std::to_string(kVesicleCacheFormat));
  for (const auto &[name, change] : changes) {
    GeometryParams q = g;
    change(q);
    const std::vector<std::string> got = lines(VesicleCacheKeyText(q, 1.0));
    ASSERT_EQ(got.size(), ref.size()) << name;
    std::vector<std::string> differ;
    for (size_t k = 0; k < ref.size(); ++k)
      if (got[k] != ref[k]) differ.push_back(got[k].substr(0, got[k].find(' ')));
    EXPECT_EQ(differ, std::vector<std::string>{name});
  }
  EXPECT_NE(VesicleCacheKeyText(g, std::nextafter(1.0, 2.0)), base);
  GeometryParams elsewhere = g;
  elsewhere.cache = "/elsewhere";
  EXPECT_EQ(VesicleCacheKeyText(elsewhere, 1.0), base);
  const std::string file = VesicleCacheFile(elsewhere, 1.0);
  EXPECT_EQ(file.size(), std::string("/elsewhere/").size() + 16 + 3) << file;
  EXPECT_EQ(file.substr(file.size() - 3), ".h5");
  const char empty[] = "";
  EXPECT_EQ(Fnv1a64(empty, 0), 0xcbf29ce484222325ULL); // the FNV-1a 64 test vectors
  EXPECT_EQ(Fnv1a64("a", 1), 0xaf63dc4c8601ec8cULL);
}

// A value that is empty or names a file fails naming the option; none turns the cache off; the
// default follows SPAMGUV_CACHE, XDG_CACHE_HOME (when absolute) and HOME, in that order.
TEST(VesicleCache, OptionValuesAndDefaults) {
  TempDir dir(PETSC_COMM_SELF);
  const std::string file = dir.path() + "/file";
  std::ofstream(file) << "x\n";
  std::string d = "unchanged";
  EXPECT_EQ(ResolveVesicleCache(PETSC_COMM_SELF, "none", "-geom_cache", &d), 0);
  EXPECT_TRUE(d.empty());
  EXPECT_NE(Quietly([&] { return ResolveVesicleCache(PETSC_COMM_SELF, "", "-geom_cache", &d); }),
            0);
  EXPECT_NE(Quietly([&] { return ResolveVesicleCache(PETSC_COMM_SELF, file, "-geom_cache", &d); }),
            0);
  EXPECT_EQ(ResolveVesicleCache(PETSC_COMM_SELF, dir.path() + "/new/", "-geom_cache", &d), 0);
  EXPECT_EQ(d, dir.path() + "/new"); // made at the first store
  GeometryParams g;
  EXPECT_NE(Quietly([&] { return GeometryFromOptions({{"-geom_cache", file}}, &g); }), 0);
  PetscOptionsClearValue(nullptr, "-geom_cache");

  const char *names[3] = {"SPAMGUV_CACHE", "XDG_CACHE_HOME", "HOME"};
  std::string saved[3];
  bool had[3];
  for (int k = 0; k < 3; ++k) {
    const char *v = std::getenv(names[k]);
    had[k] = v != nullptr;
    if (v) saved[k] = v;
  }
  std::string source;
  setenv("SPAMGUV_CACHE", "/a", 1);
  setenv("XDG_CACHE_HOME", "/x", 1);
  setenv("HOME", "/h", 1);
  EXPECT_EQ(DefaultVesicleCache(&source), "/a");
  unsetenv("SPAMGUV_CACHE");
  EXPECT_EQ(DefaultVesicleCache(&source), "/x/spamguv");
  setenv("XDG_CACHE_HOME", "relative", 1);
  EXPECT_EQ(DefaultVesicleCache(&source), "/h/.cache/spamguv");
  unsetenv("XDG_CACHE_HOME");
  unsetenv("HOME");
  EXPECT_EQ(DefaultVesicleCache(&source), "none");
  for (int k = 0; k < 3; ++k) {
    if (had[k])
      setenv(names[k], saved[k].c_str(), 1);
    else
      unsetenv(names[k]);
  }
}

// A cache directory that cannot be made (its parent is a file) costs a warning: the vesicle is
// built as without the cache, and the next build anneals again.
TEST(VesicleCache, UnwritableDirectoryIsNoError) {
  TempDir dir(PETSC_COMM_SELF);
  std::ofstream(dir.path() + "/file") << "x\n";
  const GeometryParams g = SmallVesicle(dir.path() + "/file/cache");
  ThreeBuilds b;
  ASSERT_EQ(BuildThreeTimes(PETSC_COMM_SELF, g, SigmaFor(g), &b), 0);
  EXPECT_EQ(b.counts.failed, 2);
  EXPECT_EQ(b.counts.stored, 0);
  EXPECT_EQ(b.counts.misses, 2);
  EXPECT_TRUE(SameParticles(b.annealed, b.first));
  EXPECT_TRUE(SameParticles(b.annealed, b.second));
}

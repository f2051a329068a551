#include "spamguv/geometry/geometry_cache.hpp"

#include "spamguv/core/files.hpp"

#include <hdf5.h>

#include <cerrno>
#include <cinttypes>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <gnu/libc-version.h>
#endif

namespace spamguv {

VesicleCacheCounters &VesicleCacheStats() {
  static VesicleCacheCounters counters;
  return counters;
}

std::string DefaultVesicleCache(std::string *source) {
  const char *v = std::getenv("SPAMGUV_CACHE");
  if (v && *v) {
    *source = "$SPAMGUV_CACHE";
    return v;
  }
  v = std::getenv("XDG_CACHE_HOME");
  if (v && v[0] == '/') { // the XDG specification ignores a relative path
    *source = "$XDG_CACHE_HOME";
    return std::string(v) + "/spamguv";
  }
  v = std::getenv("HOME");
  if (v && *v) {
    *source = "$HOME";
    return std::string(v) + "/.cache/spamguv";
  }
  *source = "neither $SPAMGUV_CACHE, $XDG_CACHE_HOME nor $HOME set";
  return "none";
}

// Rank 0's text on every rank.
static PetscErrorCode BcastString(MPI_Comm comm, std::string *s) {
  unsigned long long size = s->size();
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, 0, comm));
  s->resize(size);
  if (size) PetscCallMPI(MPI_Bcast(s->data(), (PetscMPIInt)size, MPI_CHAR, 0, comm));
  PetscFunctionReturn(0);
}

PetscErrorCode ResolveVesicleCache(MPI_Comm comm, const std::string &value,
                                   const std::string &source, std::string *dir) {
  static const char allowed[] = "allowed: a directory (made when missing) or none";
  std::string v = value; // rank 0's: the environment of the ranks may differ
  PetscFunctionBeginUser;
  PetscCall(BcastString(comm, &v));
  PetscCheck(!v.empty(), comm, PETSC_ERR_USER_INPUT, "Option %s has an empty value; %s",
             source.c_str(), allowed);
  if (v == "none") {
    dir->clear();
    PetscFunctionReturn(0);
  }
  PetscCheck(v.size() < PETSC_MAX_PATH_LEN - 64, comm, PETSC_ERR_USER_INPUT,
             "Option %s = %s is too long: at most %d characters; %s", source.c_str(), v.c_str(),
             PETSC_MAX_PATH_LEN - 65, allowed);
  PetscCall(CheckOnRoot(comm, PETSC_ERR_USER_INPUT, [&]() -> std::string {
    struct stat st;
    if (stat(v.c_str(), &st) != 0 || S_ISDIR(st.st_mode)) return "";
    return "Option " + source + " = " + v + " is not a directory; " + allowed;
  }));
  while (v.size() > 1 && v.back() == '/')
    v.pop_back();
  *dir = v;
  PetscFunctionReturn(0);
}

// The compiler, its floating-point flags and the C library: another of them may round the
// anneal's arithmetic or its cos, atan2 and exp differently.
static std::string BuildIdentity() {
  std::string s;
#if defined(__clang__)
  s = "clang " __clang_version__;
#elif defined(__GNUC__)
  s = "gcc " __VERSION__;
#else
  s = "unknown compiler";
#endif
#if defined(__FMA__)
  s += " fma";
#endif
#if defined(__FAST_MATH__)
  s += " fast-math";
#endif
  s += " eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
       "." + std::to_string(EIGEN_MINOR_VERSION);
#if defined(__GLIBC__)
  s += std::string(" glibc ") + gnu_get_libc_version();
#endif
  return s;
}

std::string VesicleCacheKeyText(const GeometryParams &g, double sigma) {
  std::string t;
  auto line = [&t](const char *name, const std::string &value) {
    t += name;
    t += ' ';
    t += value;
    t += '\n';
  };
  auto real = [](double v) {
    char buf[40];
    snprintf(buf, sizeof(buf), "%.17g", v);
    return std::string(buf);
  };
  auto integer = [](PetscInt v) { return std::to_string((long long)v); };
  line("spamguv_vesicle_cache", std::to_string(kVesicleCacheFormat));
  line("build", BuildIdentity());
  line("shape", ShapeNames()[(int)g.shape]);
  line("radius", real(g.radius));
  line("axes", real(g.axes[0]) + " " + real(g.axes[1]) + " " + real(g.axes[2]));
  line("patch_side", real(g.patch_side));
  line("rho_star", real(g.rho_star));
  line("n_particles", integer(g.n_particles));
  line("seed", integer(g.seed));
  line("jitter", real(g.jitter));
  line("surface", SurfaceNames()[(int)g.surface]);
  line("order", OrderNames()[(int)g.order]);
  line("band_rows", real(g.band_rows));
  line("anneal_a", real(g.anneal_a));
  line("anneal_steps", integer(g.anneal_steps));
  line("anneal_cfl", real(g.anneal_cfl));
  line("anneal_damping", real(g.anneal_damping));
  line("constraint_tol", real(g.constraint_tol));
  line("bumps", integer(g.bumps));
  line("bump_amplitude", real(g.bump_amplitude));
  line("bump_width", real(g.bump_width));
  line("sigma", real(sigma));
  return t;
}

std::uint64_t Fnv1a64(const void *bytes, std::size_t size, std::uint64_t h) {
  const unsigned char *p = static_cast<const unsigned char *>(bytes);
  for (std::size_t k = 0; k < size; ++k) {
    h ^= p[k];
    h *= 0x100000001b3ULL;
  }
  return h;
}

static std::string Hex(std::uint64_t v) {
  char buf[24];
  snprintf(buf, sizeof(buf), "%016" PRIx64, v);
  return buf;
}

std::string VesicleCacheFile(const GeometryParams &g, double sigma) {
  if (g.cache.empty()) return "";
  const std::string key = VesicleCacheKeyText(g, sigma);
  return g.cache + "/" + Hex(Fnv1a64(key.data(), key.size())) + ".h5";
}

bool VesicleCacheApplies(const GeometryParams &g, double sigma) {
  // the scatter counts of 3 N doubles are ints
  return !g.cache.empty() && g.anneal_steps > 0 && 3.0 * g.ParticleCount(sigma) < INT_MAX;
}

namespace {

// What a cache file holds, in particle-id order on rank 0.
struct CacheRecord {
  std::vector<double> pos;          // 3 N
  std::vector<std::int64_t> sites;  // N in the band order, else empty
  std::int64_t ints[3] = {0, 0, 0}; // AnnealReport: steps, neighbour_builds, projections
  double reals[2] = {0.0, 0.0};     // AnnealReport: kinetic, max_offset
  std::uint64_t Checksum() const {
    std::uint64_t h = Fnv1a64(pos.data(), pos.size() * sizeof(double));
    h = Fnv1a64(sites.data(), sites.size() * sizeof(std::int64_t), h);
    h = Fnv1a64(ints, sizeof(ints), h);
    return Fnv1a64(reals, sizeof(reals), h);
  }
};

const char *const kIntNames[3] = {"anneal_steps", "neighbour_builds", "projections"};
const char *const kRealNames[2] = {"kinetic", "max_offset"};

// An HDF5 handle closed when it goes out of scope.
class Handle {
public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle &) = delete;
  Handle &operator=(const Handle &) = delete;
  ~Handle() { Close(); }
  hid_t id() const { return id_; }
  bool ok() const { return id_ >= 0; }
  bool Close() {
    const bool fine = id_ < 0 || close_(id_) >= 0;
    id_ = -1;
    return fine;
  }

private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

bool WriteAttribute(hid_t f, const char *name, hid_t type, const void *value, hsize_t count) {
  Handle space(H5Screate_simple(1, &count, nullptr), H5Sclose);
  if (!space.ok()) return false;
  Handle a(H5Acreate2(f, name, type, space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return a.ok() && H5Awrite(a.id(), type, value) >= 0 && a.Close();
}

bool ReadAttribute(hid_t f, const char *name, hid_t type, void *value, hssize_t count) {
  if (H5Aexists(f, name) <= 0) return false;
  Handle a(H5Aopen(f, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return false;
  Handle space(H5Aget_space(a.id()), H5Sclose);
  return space.ok() && H5Sget_simple_extent_npoints(space.id()) == count &&
         H5Aread(a.id(), type, value) >= 0;
}

bool WriteText(hid_t f, const char *name, const std::string &text) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!type.ok() || H5Tset_size(type.id(), std::max<std::size_t>(1, text.size())) < 0) return false;
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (!space.ok()) return false;
  Handle a(H5Acreate2(f, name, type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return a.ok() && H5Awrite(a.id(), type.id(), text.c_str()) >= 0 && a.Close();
}

bool ReadText(hid_t f, const char *name, std::string *text) {
  if (H5Aexists(f, name) <= 0) return false;
  Handle a(H5Aopen(f, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return false;
  Handle type(H5Aget_type(a.id()), H5Tclose);
  if (!type.ok() || H5Tget_class(type.id()) != H5T_STRING || H5Tis_variable_str(type.id()) != 0)
    return false;
  const std::size_t size = H5Tget_size(type.id());
  if (size == 0 || size > (1u << 20)) return false;
  std::vector<char> buf(size + 1, '\0');
  if (H5Aread(a.id(), type.id(), buf.data()) < 0) return false;
  text->assign(buf.data(), strnlen(buf.data(), size));
  return true;
}

bool WriteArray(hid_t f, const char *name, hid_t file_type, hid_t mem_type, const void *data,
                int rank, const hsize_t *dims) {
  Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  if (!space.ok()) return false;
  Handle d(H5Dcreate2(f, name, file_type, space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose);
  return d.ok() && H5Dwrite(d.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0 &&
         d.Close();
}

// Reads the dataset name of exactly the shape dims; "" or what is wrong.
std::string ReadArray(hid_t f, const char *name, hid_t mem_type, void *data, int rank,
                      const hsize_t *dims) {
  if (H5Lexists(f, name, H5P_DEFAULT) <= 0) return std::string("no dataset ") + name;
  Handle d(H5Dopen2(f, name, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) return std::string("cannot open the dataset ") + name;
  Handle space(H5Dget_space(d.id()), H5Sclose);
  hsize_t have[2] = {0, 0};
  if (!space.ok() || H5Sget_simple_extent_ndims(space.id()) != rank ||
      H5Sget_simple_extent_dims(space.id(), have, nullptr) != rank)
    return std::string("the dataset ") + name + " has another shape";
  for (int k = 0; k < rank; ++k)
    if (have[k] != dims[k])
      return std::string("the dataset ") + name + " holds " + std::to_string(have[0]) +
             " particles, not " + std::to_string(dims[0]);
  if (H5Dread(d.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    return std::string("cannot read the dataset ") + name + " (truncated or damaged file)";
  return "";
}

enum class Lookup : int { Hit, Missing, Rejected };

// Rank 0: the record of file, verified against the key text; *why says what is wrong.
Lookup ReadRecord(const std::string &file, const std::string &key, PetscInt n, bool with_sites,
                  CacheRecord *r, std::string *why) {
  if (access(file.c_str(), F_OK) != 0) return Lookup::Missing;
  QuietHdf5 quiet;
  if (H5Fis_hdf5(file.c_str()) <= 0) {
    *why = "not an HDF5 file";
    return Lookup::Rejected;
  }
  Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) {
    *why = "the HDF5 file cannot be opened (truncated or damaged)";
    return Lookup::Rejected;
  }
  std::string stored;
  if (!ReadText(f.id(), "key", &stored)) {
    *why = "no attribute key (not a vesicle cache file, or damaged)";
    return Lookup::Rejected;
  }
  if (stored != key) {
    *why = "its key text differs from this vesicle's (another version, or a hash collision)";
    return Lookup::Rejected;
  }
  const hsize_t dims[2] = {(hsize_t)n, 3};
  r->pos.resize(3 * (std::size_t)n);
  *why = ReadArray(f.id(), "positions", H5T_NATIVE_DOUBLE, r->pos.data(), 2, dims);
  if (why->empty() && with_sites) {
    r->sites.resize(n);
    *why = ReadArray(f.id(), "sites", H5T_NATIVE_INT64, r->sites.data(), 1, dims);
  }
  if (!why->empty()) return Lookup::Rejected;
  bool ok = true;
  for (int k = 0; k < 3; ++k)
    ok = ok && ReadAttribute(f.id(), kIntNames[k], H5T_NATIVE_INT64, &r->ints[k], 1);
  for (int k = 0; k < 2; ++k)
    ok = ok && ReadAttribute(f.id(), kRealNames[k], H5T_NATIVE_DOUBLE, &r->reals[k], 1);
  std::uint64_t sum = 0;
  ok = ok && ReadAttribute(f.id(), "checksum", H5T_NATIVE_UINT64, &sum, 1);
  if (!ok) {
    *why = "the anneal report or the checksum is missing (damaged file)";
    return Lookup::Rejected;
  }
  if (sum != r->Checksum()) {
    *why =
        "checksum " + Hex(r->Checksum()) + " of the data, " + Hex(sum) + " stored (damaged file)";
    return Lookup::Rejected;
  }
  for (const std::int64_t s : r->sites)
    if (s < 0 || s >= n) {
      *why = "a lattice site out of range (damaged file)";
      return Lookup::Rejected;
    }
  return Lookup::Hit;
}

// mkdir -p; "" or the reason it failed.
std::string MakeDirectories(const std::string &dir) {
  for (std::size_t k = 1; k <= dir.size(); ++k) {
    if (k < dir.size() && dir[k] != '/') continue;
    const std::string part = dir.substr(0, k);
    if (mkdir(part.c_str(), 0777) != 0 && errno != EEXIST)
      return "cannot make " + part + ": " + std::strerror(errno);
  }
  struct stat st;
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return dir + " is not a directory";
  return "";
}

// Rank 0: writes the record to a temporary file beside file, flushes it to the disk and renames
// it to file; "" or the reason it failed (the temporary file is removed then).
std::string WriteRecord(const std::string &dir, const std::string &file, const std::string &key,
                        const CacheRecord &r) {
  const std::string made = MakeDirectories(dir);
  if (!made.empty()) return made;
  char host[256] = "host";
  gethostname(host, sizeof(host) - 1);
  host[sizeof(host) - 1] = '\0';
  const std::string tmp = file + ".tmp." + host + "." + std::to_string((long long)getpid());
  QuietHdf5 quiet;
  bool ok;
  {
    Handle f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!f.ok()) return "cannot create " + tmp + ": " + std::strerror(errno);
    const hsize_t dims[2] = {r.pos.size() / 3, 3};
    const int format = kVesicleCacheFormat;
    const std::uint64_t sum = r.Checksum();
    ok = WriteText(f.id(), "key", key) &&
         WriteAttribute(f.id(), "spamguv_vesicle_cache", H5T_NATIVE_INT, &format, 1) &&
         WriteAttribute(f.id(), "checksum", H5T_NATIVE_UINT64, &sum, 1) &&
         WriteArray(f.id(), "positions", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, r.pos.data(), 2, dims);
    if (ok && !r.sites.empty())
      ok = WriteArray(f.id(), "sites", H5T_STD_I64LE, H5T_NATIVE_INT64, r.sites.data(), 1, dims);
    for (int k = 0; k < 3; ++k)
      ok = ok && WriteAttribute(f.id(), kIntNames[k], H5T_NATIVE_INT64, &r.ints[k], 1);
    for (int k = 0; k < 2; ++k)
      ok = ok && WriteAttribute(f.id(), kRealNames[k], H5T_NATIVE_DOUBLE, &r.reals[k], 1);
    ok = f.Close() && ok;
  }
  std::string why = ok ? "" : "writing " + tmp + " failed (is the disk full?)";
  if (why.empty()) {
    const int fd = open(tmp.c_str(), O_RDONLY);
    if (fd < 0 || fsync(fd) != 0) why = "cannot flush " + tmp + ": " + std::strerror(errno);
    if (fd >= 0) close(fd);
  }
  if (why.empty() && std::rename(tmp.c_str(), file.c_str()) != 0)
    why = "cannot rename " + tmp + " to " + file + ": " + std::strerror(errno);
  if (!why.empty()) std::remove(tmp.c_str());
  return why;
}

// Per-rank element counts and offsets of blocks of `per` values per owned particle, on rank 0.
PetscErrorCode BlockLayout(const ParticleSet &ps, int per, std::vector<int> *counts,
                           std::vector<int> *offsets) {
  PetscMPIInt size, rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(ps.comm(), &size));
  PetscCallMPI(MPI_Comm_rank(ps.comm(), &rank));
  const int mine = per * (int)ps.owned();
  counts->assign(size, 0);
  offsets->assign(size, 0);
  PetscCallMPI(MPI_Gather(&mine, 1, MPI_INT, counts->data(), 1, MPI_INT, 0, ps.comm()));
  if (!rank)
    for (PetscMPIInt q = 1; q < size; ++q)
      (*offsets)[q] = (*offsets)[q - 1] + (*counts)[q - 1];
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode LoadCachedVesicle(const GeometryParams &g, double sigma, ParticleSet &ps,
                                 AnnealReport *report, bool *hit) {
  MPI_Comm comm = ps.comm();
  PetscMPIInt rank;
  CacheRecord r;
  std::string why;
  int status = (int)Lookup::Missing;
  PetscFunctionBeginUser;
  *hit = false;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::string file = VesicleCacheFile(g, sigma);
  const bool with_sites = g.order == ParticleOrder::Bands;
  if (!rank)
    status = (int)ReadRecord(file, VesicleCacheKeyText(g, sigma), ps.size(), with_sites, &r, &why);
  PetscCallMPI(MPI_Bcast(&status, 1, MPI_INT, 0, comm));
  if (status == (int)Lookup::Missing) {
    ++VesicleCacheStats().misses;
    PetscCall(PetscInfo(nullptr, "Vesicle cache: no file %s\n", file.c_str()));
    PetscFunctionReturn(0);
  }
  if (status == (int)Lookup::Rejected) {
    ++VesicleCacheStats().rejected;
    PetscCall(BcastString(comm, &why));
    PetscCall(PetscPrintf(comm, "Vesicle cache %s: %s; annealing again and replacing it\n",
                          file.c_str(), why.c_str()));
    PetscFunctionReturn(0);
  }
  std::vector<int> counts, offsets;
  std::vector<double> mine(3 * ps.owned());
  PetscCall(BlockLayout(ps, 3, &counts, &offsets));
  PetscCallMPI(MPI_Scatterv(r.pos.data(), counts.data(), offsets.data(), MPI_DOUBLE, mine.data(),
                            (int)mine.size(), MPI_DOUBLE, 0, comm));
  for (PetscInt i = 0; i < ps.owned(); ++i)
    ps.pos()[i] = Vec3(mine[3 * i], mine[3 * i + 1], mine[3 * i + 2]);
  if (with_sites) {
    std::vector<std::int64_t> sites(ps.owned());
    PetscCall(BlockLayout(ps, 1, &counts, &offsets));
    PetscCallMPI(MPI_Scatterv(r.sites.data(), counts.data(), offsets.data(), MPI_INT64_T,
                              sites.data(), (int)sites.size(), MPI_INT64_T, 0, comm));
    ps.SetSites(std::vector<PetscInt>(sites.begin(), sites.end()));
  }
  PetscCallMPI(MPI_Bcast(r.ints, 3, MPI_INT64_T, 0, comm));
  PetscCallMPI(MPI_Bcast(r.reals, 2, MPI_DOUBLE, 0, comm));
  if (report) {
    report->steps = (PetscInt)r.ints[0];
    report->neighbour_builds = (PetscInt)r.ints[1];
    report->projections = (PetscInt)r.ints[2];
    report->kinetic = r.reals[0];
    report->max_offset = r.reals[1];
  }
  ++VesicleCacheStats().hits;
  *hit = true;
  PetscCall(PetscInfo(nullptr, "Vesicle cache: read %s\n", file.c_str()));
  PetscFunctionReturn(0);
}

PetscErrorCode StoreCachedVesicle(const GeometryParams &g, double sigma, const ParticleSet &ps,
                                  const AnnealReport &report) {
  static bool warned = false; // one warning per run
  MPI_Comm comm = ps.comm();
  PetscMPIInt rank;
  CacheRecord r;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::vector<double> mine(3 * ps.owned());
  for (PetscInt i = 0; i < ps.owned(); ++i)
    for (int d = 0; d < 3; ++d)
      mine[3 * i + d] = ps.pos()[i][d];
  std::vector<int> counts, offsets;
  PetscCall(BlockLayout(ps, 3, &counts, &offsets));
  if (!rank) r.pos.resize(3 * (std::size_t)ps.size());
  PetscCallMPI(MPI_Gatherv(mine.data(), (int)mine.size(), MPI_DOUBLE, r.pos.data(), counts.data(),
                           offsets.data(), MPI_DOUBLE, 0, comm));
  if (g.order == ParticleOrder::Bands) {
    std::vector<std::int64_t> sites(ps.owned());
    for (PetscInt i = 0; i < ps.owned(); ++i)
      sites[i] = ps.site(i);
    PetscCall(BlockLayout(ps, 1, &counts, &offsets));
    if (!rank) r.sites.resize(ps.size());
    PetscCallMPI(MPI_Gatherv(sites.data(), (int)sites.size(), MPI_INT64_T, r.sites.data(),
                             counts.data(), offsets.data(), MPI_INT64_T, 0, comm));
  }
  r.ints[0] = report.steps;
  r.ints[1] = report.neighbour_builds;
  r.ints[2] = report.projections;
  r.reals[0] = report.kinetic;
  r.reals[1] = report.max_offset;
  const std::string file = VesicleCacheFile(g, sigma);
  std::string why;
  if (!rank) why = WriteRecord(g.cache, file, VesicleCacheKeyText(g, sigma), r);
  PetscCall(BcastString(comm, &why));
  if (why.empty()) {
    ++VesicleCacheStats().stored;
    PetscCall(PetscInfo(nullptr, "Vesicle cache: wrote %s\n", file.c_str()));
    PetscFunctionReturn(0);
  }
  ++VesicleCacheStats().failed;
  if (!warned)
    PetscCall(PetscPrintf(comm,
                          "Warning: option -geom_cache %s: the vesicle is not stored (%s); the "
                          "run goes on without the cache\n",
                          g.cache.c_str(), why.c_str()));
  warned = true;
  PetscFunctionReturn(0);
}

} // namespace spamguv

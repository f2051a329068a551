// Helpers of the vesicle-cache tests: a record of what BuildVesicle gave on this rank, bitwise
// comparisons of two records, and temporary cache directories.
#pragma once

#include "spamguv/geometry/geometry_cache.hpp"
#include "test_util.hpp"

#include <cstring>
#include <filesystem>

namespace spamguv::test {

/// What one rank holds after BuildVesicle.
struct VesicleRecord {
  std::vector<Vec3> pos; ///< owned positions
  std::vector<PetscInt> sites;
  AnnealReport report;
  PetscInt begin = 0, end = 0, ghosts = 0;
  double halo = 0.0;
};

/// A rough sphere of n particles with 10 bumps in the band order (sites and positions both
/// matter), with the cache in dir.
inline GeometryParams RoughBandedSphere(PetscInt n, const std::string &dir) {
  GeometryParams g = Sphere(n, 2.0, Surface::Rough, 100);
  g.bumps = 10;
  g.order = ParticleOrder::Bands;
  g.cache = dir;
  return g;
}

/// Builds the vesicle of g on comm (cache as g.cache says) and records it.
inline PetscErrorCode BuildAndRecord(MPI_Comm comm, const GeometryParams &g, double sigma,
                                     VesicleRecord *r) {
  ParticleSet ps;
  PetscFunctionBeginUser;
  PetscCall(BuildVesicle(comm, g, sigma, ps, &r->report));
  r->pos.assign(ps.pos().begin(), ps.pos().begin() + ps.owned());
  r->sites.resize(ps.owned());
  for (PetscInt i = 0; i < ps.owned(); ++i)
    r->sites[i] = ps.site(i);
  r->begin = ps.begin();
  r->end = ps.end();
  r->ghosts = ps.ghosts();
  r->halo = ps.halo();
  PetscFunctionReturn(0);
}

/// Same ownership, no ghosts in either, and bitwise the same positions and sites.
inline bool SameParticles(const VesicleRecord &a, const VesicleRecord &b) {
  return a.begin == b.begin && a.end == b.end && a.ghosts == 0 && b.ghosts == 0 &&
         a.halo == b.halo && a.pos.size() == b.pos.size() && a.sites == b.sites &&
         std::memcmp(a.pos.data(), b.pos.data(), a.pos.size() * sizeof(Vec3)) == 0;
}

/// Bitwise the same anneal report.
inline bool SameReport(const AnnealReport &a, const AnnealReport &b) {
  return a.steps == b.steps && a.neighbour_builds == b.neighbour_builds &&
         a.projections == b.projections &&
         std::memcmp(&a.kinetic, &b.kinetic, sizeof(double)) == 0 &&
         std::memcmp(&a.max_offset, &b.max_offset, sizeof(double)) == 0;
}

/// Counter differences since before.
inline VesicleCacheCounters CountsSince(const VesicleCacheCounters &before) {
  const VesicleCacheCounters &now = VesicleCacheStats();
  return {now.hits - before.hits, now.misses - before.misses, now.rejected - before.rejected,
          now.stored - before.stored, now.failed - before.failed};
}

/// The vesicle of g built on comm without the cache (annealed), then twice with g.cache (first,
/// second), and what the cache did meanwhile.
struct ThreeBuilds {
  VesicleRecord annealed, first, second;
  VesicleCacheCounters counts;
};
inline PetscErrorCode BuildThreeTimes(MPI_Comm comm, const GeometryParams &g, double sigma,
                                      ThreeBuilds *b) {
  GeometryParams plain = g;
  plain.cache.clear();
  PetscFunctionBeginUser;
  PetscCall(BuildAndRecord(comm, plain, sigma, &b->annealed));
  const VesicleCacheCounters before = VesicleCacheStats();
  PetscCall(BuildAndRecord(comm, g, sigma, &b->first));
  PetscCall(BuildAndRecord(comm, g, sigma, &b->second));
  b->counts = CountsSince(before);
  PetscFunctionReturn(0);
}

/// A new empty directory (rank 0 of comm makes it; every rank gets its name), removed with
/// everything in it when the object goes.
class TempDir {
public:
  explicit TempDir(MPI_Comm comm) : comm_(comm) {
    char name[PETSC_MAX_PATH_LEN] = "";
    int rank;
    MPI_Comm_rank(comm_, &rank);
    if (!rank) {
      const std::string base = std::filesystem::temp_directory_path() / "spamguv-cache-XXXXXX";
      std::strncpy(name, base.c_str(), sizeof(name) - 1);
      if (!mkdtemp(name)) name[0] = '\0';
    }
    MPI_Bcast(name, sizeof(name), MPI_CHAR, 0, comm_);
    path_ = name;
  }
  TempDir(const TempDir &) = delete;
  TempDir &operator=(const TempDir &) = delete;
  ~TempDir() {
    int rank;
    MPI_Barrier(comm_);
    MPI_Comm_rank(comm_, &rank);
    std::error_code ec;
    if (!rank && !path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  const std::string &path() const { return path_; }

private:
  MPI_Comm comm_;
  std::string path_;
};

} // namespace spamguv::test

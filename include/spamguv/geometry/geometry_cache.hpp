// Cache of annealed vesicles: BuildVesicle reads the particles of an earlier anneal with the same
// options from DIR/KEY.h5 instead of annealing again, and stores them after an anneal.
//
// The key is the FNV-1a 64 hash (16 hex digits, the file's name) of a canonical text that holds
// every field of GeometryParams that shapes the particles, sigma, kVesicleCacheFormat and the
// compiler. A file holds, in particle-id (global index) order, the positions (N x 3 doubles) and,
// in the band order, the lattice sites (N int64); as attributes the key text, the AnnealReport
// and a FNV-1a 64 checksum over the raw bytes of the arrays and the report. A file whose key
// text, size or checksum differs, or that cannot be read, is reported in one line, annealed
// again and replaced.
//
// Rank 0 does all file access with HDF5 alone and scatters the particles to the blocks of the
// ParticleSet's ownership, so the same file serves any number of ranks, and the particles read
// are bitwise those of the anneal. A file is written to a temporary name in the same directory
// and renamed, so a killed run never leaves a partial cache file under the key's name (at most a
// stale DIR/KEY.h5.tmp.HOST.PID). A directory that cannot be written costs one warning line and
// the run goes on without storing. Vesicles without an anneal (-geom_anneal_steps 0) are built
// directly: that is faster than a read.
#pragma once

#include "spamguv/geometry/geometry.hpp"

namespace spamguv {

/// Version of the cache files and of what they hold. Raise it whenever the initial placement,
/// the band order, the anneal, the bumps or the layout of a file change: files written under
/// another value have another key and are never read.
constexpr int kVesicleCacheFormat = 1;

/// What the cache did in this process (every rank of a collective build counts the same).
struct VesicleCacheCounters {
  PetscInt hits = 0;     ///< builds read from a valid file
  PetscInt misses = 0;   ///< builds that found no file
  PetscInt rejected = 0; ///< files that did not verify (damaged, another key, unreadable)
  PetscInt stored = 0;   ///< files written
  PetscInt failed = 0;   ///< writes that failed (directory not writable, disk full)
};
VesicleCacheCounters &VesicleCacheStats();

/// Default of -geom_cache: $SPAMGUV_CACHE, else $XDG_CACHE_HOME/spamguv (an absolute
/// XDG_CACHE_HOME), else $HOME/.cache/spamguv, else "none". *source names where it came from.
std::string DefaultVesicleCache(std::string *source);
/// The cache directory of value ("" for none). Fails naming source (the option or the variable)
/// and the allowed values when value is empty or names something that is not a directory.
/// Collective.
PetscErrorCode ResolveVesicleCache(MPI_Comm comm, const std::string &value,
                                   const std::string &source, std::string *dir);

/// The canonical text of the cache key (one "name value" line per field, reals with %.17g).
std::string VesicleCacheKeyText(const GeometryParams &g, double sigma);
/// FNV-1a 64 of bytes, continuing from h.
std::uint64_t Fnv1a64(const void *bytes, std::size_t size, std::uint64_t h = 0xcbf29ce484222325ULL);
/// The cache file of the vesicle: g.cache/KEY.h5 ("" when g.cache is empty).
std::string VesicleCacheFile(const GeometryParams &g, double sigma);
/// Whether BuildVesicle uses the cache for g: a directory is set and the vesicle is annealed.
bool VesicleCacheApplies(const GeometryParams &g, double sigma);

/// Fills the owned particles of ps (created by BuildVesicle with its layout) and, when report is
/// not nullptr, the AnnealReport from the cache file. The report is the stored one: that of the
/// run that annealed, whose kinetic energy was summed over its own ranks (the last bits can differ
/// from a sum over another number of ranks). *hit is false, with ps untouched, when there is no
/// valid file. Collective on ps.comm().
PetscErrorCode LoadCachedVesicle(const GeometryParams &g, double sigma, ParticleSet &ps,
                                 AnnealReport *report, bool *hit);
/// Writes the owned particles of ps and the report to the cache file, atomically. A failure is
/// a warning (the first one of the run only), not an error. Collective on ps.comm().
PetscErrorCode StoreCachedVesicle(const GeometryParams &g, double sigma, const ParticleSet &ps,
                                  const AnnealReport &report);

} // namespace spamguv

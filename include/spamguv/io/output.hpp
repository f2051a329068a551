// Particle time series of a run: the per-particle fields written to HDF5 through PETSc's viewer
// with timestepping, and an XDMF index beside the file (run.xmf for run.h5) that ParaView and
// VisIt open as a temporal collection of surfaces: the particles' triangles, or points where no
// triangulation can be made. Fields that do not change (the positions, density
// and curvature of a static membrane) are written once under /static; the evolving ones under
// /fields, one timestep per output; the output times in /time. The XDMF is rewritten after every
// output, so it is valid while the run goes on.
#pragma once

#include "spamguv/core/files.hpp"

#include <petscts.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace spamguv {

struct OutputParams {
  std::string file;       ///< HDF5 time series ("" for none)
  double interval = 10.0; ///< simulated time between outputs [us]
  bool overwrite = false; ///< replace an existing file of the same name
  PetscErrorCode SetFromOptions(MPI_Comm comm);
};

/// Attributes that say where a file came from. Write adds the program version and source
/// revision, the number of ranks and the whole options database to the run's own parameters.
struct Provenance {
  std::vector<std::pair<std::string, double>> numbers;
  std::vector<std::pair<std::string, std::string>> texts;
  /// Attributes of the root group, each name preceded by prefix. Collective.
  PetscErrorCode Write(PetscViewer v, const std::string &prefix = "") const;
};

/// Times that are due every interval [us], for TS monitors.
struct Schedule {
  double interval = 1.0, next = 0.0; ///< [us]
  double end = INFINITY;             ///< the run's end time [us] (a coupled run solves in pieces)
  /// A call at t is due at or after next, at the end of the run and when the TS failed, but never
  /// at or before previous, the time of the last write [us].
  PetscErrorCode Due(TS ts, double t, double previous, bool *due) const;
  /// next becomes the first multiple of interval after t.
  void Advance(double t);
  /// end becomes the TS's end time: call before a coupled run cuts it into pieces.
  PetscErrorCode EndFrom(TS ts);
};

/// Where a series stands: the outputs written so far and the time of the next one [us].
struct OutputCursor {
  PetscInt count = 0;
  double next = 0.0;
};

/// The XDMF index beside an HDF5 file: run.xmf for run.h5 (FILE.xmf for any other name).
std::string XdmfPath(const std::string &h5);

class OutputSeries {
public:
  /// Called with the TS solution before each output, to bring the derived fields up to date.
  using Prepare = std::function<PetscErrorCode(Vec u)>;
  /// The surface's triangles: on each rank the ones it writes, as global particle indices (3 per
  /// triangle), or none and the reason in *why, the same on every rank. Collective.
  using Triangulate =
      std::function<PetscErrorCode(std::vector<PetscInt> *triangles, std::string *why)>;

  OutputSeries(const OutputParams &op, const Provenance &prov) : op_(op), prov_(prov) {}
  ~OutputSeries();
  bool enabled() const { return !op_.file.empty(); }
  /// A per-particle field: a named Vec of block size 1 or 3, written at every output when it
  /// varies and once otherwise. A field named "position" is the XDMF geometry.
  void AddField(Vec v, bool varies);
  /// The XDMF draws the particles as this triangulated surface (without it, or where it cannot be
  /// made, as points, which the run's output then says once). varies: the membrane moves, so the
  /// triangles are made again at each output and written when they changed.
  void SetSurface(Triangulate triangulate, bool varies);
  /// Attaches the TS monitor. resume: continue the existing series from this cursor (a restart);
  /// nullptr: a new series, whose file must not exist unless -out_overwrite. t0: the start time.
  PetscErrorCode Attach(TS ts, Prepare prepare, const OutputCursor *resume, double t0);
  static PetscErrorCode Callback(TS ts, PetscInt step, PetscReal t, Vec u, void *ctx);

  OutputCursor cursor() const { return {(PetscInt)times_.size(), schedule_.next}; }
  const std::string &file() const { return op_.file; }

private:
  struct Field {
    Vec v;
    std::string name;
    PetscInt bs;
    bool varies;
  };
  /// An XDMF topology: a triangle list, or the particles as points (cells = 0).
  struct Mesh {
    std::string dataset; ///< in the file, e.g. "static/triangles"
    PetscInt cells;      ///< triangles; 0: Polyvertex on "static/connectivity"
  };
  PetscErrorCode Write(MPI_Comm comm, double t, Vec u);
  PetscErrorCode ReadTimes(MPI_Comm comm, PetscInt count);
  PetscErrorCode NextMesh(MPI_Comm comm, std::vector<PetscInt> *write, std::string *dataset);
  PetscErrorCode WriteXdmf(MPI_Comm comm) const;

  OutputParams op_;
  Provenance prov_;
  Prepare prepare_;
  std::vector<Field> fields_;
  std::vector<double> times_;
  Schedule schedule_;
  Triangulate triangulate_;
  bool surface_varies_ = false, points_written_ = false, told_ = false;
  std::vector<PetscInt> triangles_; // this rank's part of the last triangle mesh
  std::vector<Mesh> meshes_;        // the topologies written so far
  std::vector<size_t> grid_mesh_;   // the topology of each output
  PetscInt n_ = 0;
  bool created_ = false, resumed_ = false;
  Vec time_ = nullptr;
};

} // namespace spamguv

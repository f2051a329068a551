// Checkpoints of a composition run and restarts from them. A checkpoint is an HDF5 file with the
// dataset /phi and root attributes holding the rest of the state: time, step, dt, the
// composition-stat's integral alpha and reference mean, the monitor's counters, where the output
// series stands, the seeds, the particle count and a checksum of the positions, and the run's
// provenance. Each one is written to FILE.tmp, closed and renamed to FILE, so a failed or killed
// write leaves the previous checkpoint as it was. The geometry is not stored: a restart rebuilds
// it from the same options and checks the count and the checksum.
#pragma once

#include "spamguv/io/output.hpp"
#include "spamguv/timestepping/monitor.hpp"

namespace spamguv {

struct CheckpointParams {
  std::string file;        ///< checkpoint written every interval and at the end ("" for none)
  double interval = 100.0; ///< simulated time between checkpoints [us]
  std::string restart;     ///< checkpoint to continue from ("" for a fresh start)
  PetscErrorCode SetFromOptions(MPI_Comm comm);
};

/// What a run needs to continue where a checkpoint left it.
struct RunState {
  double time = 0.0, dt = 0.0;     ///< [us]
  PetscInt step = 0;               ///< [-]
  double alpha = 0.0, mean0 = 0.0; ///< composition-stat integral [1/um^2] and reference <phi>_0 [-]
  MonitorState monitor;
  std::string output_file; ///< series the run was writing ("" for none)
  OutputCursor output;
  PetscInt particles = 0;         ///< N [-]
  std::string positions_checksum; ///< PositionsChecksum of the vesicle
  PetscInt init_seed = 0, geom_seed = 0;
  std::string ts_type;
};

/// Checksum of the bits of all positions, independent of their distribution over ranks.
PetscErrorCode PositionsChecksum(const ParticleSet &ps, std::string *hex);

/// Reads phi and the state of the checkpoint file. Fails naming -restart and the file when it is
/// missing, not HDF5, damaged or not a checkpoint, or when its vesicle differs from ps.
PetscErrorCode ReadCheckpoint(const ParticleSet &ps, const std::string &file, Vec phi,
                              RunState *state);
/// Sets the time, step, dt and composition-stat of a new TS to continue from state.
PetscErrorCode ApplyRunState(const RunState &state, TS ts, CompositionProblem &problem);

class Checkpointer {
public:
  /// identity: the fields of RunState that do not change during the run (N, checksum, seeds,
  /// TS type, output file).
  Checkpointer(const CheckpointParams &params, const Provenance &prov,
               const CompositionProblem &problem, const CompositionMonitor &monitor,
               const OutputSeries &output, const RunState &identity)
      : params_(params), prov_(prov), problem_(problem), monitor_(monitor), output_(output),
        state_(identity) {}
  bool enabled() const { return !params_.file.empty(); }
  /// Attaches the TS monitor (after the output's, so a checkpoint records the output just made).
  /// The first checkpoint is at the first multiple of the interval after t0 [us].
  PetscErrorCode Attach(TS ts, double t0);
  static PetscErrorCode Callback(TS ts, PetscInt step, PetscReal t, Vec u, void *ctx);

private:
  PetscErrorCode Write(TS ts, Vec u);

  CheckpointParams params_;
  const Provenance &prov_;
  const CompositionProblem &problem_;
  const CompositionMonitor &monitor_;
  const OutputSeries &output_;
  RunState state_;
  Schedule schedule_;
  double last_ = -1.0; ///< time of the last checkpoint written [us]
};

} // namespace spamguv

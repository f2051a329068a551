#include "spamguv/io/checkpoint.hpp"

#include "spamguv/core/checks.hpp"

#include <petscviewerhdf5.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace spamguv {

static const PetscInt kFormat = 1; // value of the root attribute spamguv_checkpoint

PetscErrorCode CheckpointParams::SetFromOptions(MPI_Comm comm) {
  char f[PETSC_MAX_PATH_LEN], r[PETSC_MAX_PATH_LEN];
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(f, file.c_str(), sizeof(f)));
  PetscCall(PetscStrncpy(r, restart.c_str(), sizeof(r)));
  PetscOptionsBegin(comm, nullptr, "Checkpoints", "spamguv");
  PetscCall(PetscOptionsString(
      "-checkpoint_file",
      "HDF5 checkpoint, rewritten every -checkpoint_interval and at the end (empty: none)", nullptr,
      f, f, sizeof(f), nullptr));
  PetscCall(PetscOptionsReal("-checkpoint_interval", "Simulated time between checkpoints [us]",
                             nullptr, interval, &interval, nullptr));
  PetscCall(PetscOptionsString(
      "-restart",
      "Continue the run saved in this checkpoint (the geometry options must be the same)", nullptr,
      r, r, sizeof(r), nullptr));
  PetscOptionsEnd();
  file = f;
  restart = r;
  PetscCall(CheckPositive(comm, "-checkpoint_interval", interval, "us"));
  PetscFunctionReturn(0);
}

PetscErrorCode PositionsChecksum(const ParticleSet &ps, std::string *hex) {
  std::uint64_t local = 0, global = 0;
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps.owned(); ++i) {
    std::uint64_t b[3];
    std::memcpy(b, ps.pos()[i].data(), sizeof(b));
    local += Hash64(Hash64(b[0], b[1], b[2]), 31,
                    ps.begin() + i); // a sum: independent of the ranks' blocks
  }
  PetscCallMPI(MPIU_Allreduce(&local, &global, 1, MPI_UINT64_T, MPI_SUM, ps.comm()));
  char buf[32];
  snprintf(buf, sizeof(buf), "%016" PRIx64, global);
  *hex = buf;
  PetscFunctionReturn(0);
}

// The attributes of a checkpoint, by type, bound to the fields of a state.
struct StateSlots {
  std::vector<std::pair<const char *, double *>> reals;
  std::vector<std::pair<const char *, PetscInt *>> ints;
  std::vector<std::pair<const char *, std::string *>> texts;
};

static StateSlots Slots(RunState &s) {
  return {{{"time", &s.time},
           {"dt", &s.dt},
           {"alpha", &s.alpha},
           {"stat_mean0", &s.mean0},
           {"monitor_total0", &s.monitor.total0},
           {"monitor_scale", &s.monitor.scale},
           {"monitor_worst_increase", &s.monitor.worst_increase},
           {"monitor_wall", &s.monitor.wall},
           {"output_next", &s.output.next}},
          {{"step", &s.step},
           {"monitor_increases", &s.monitor.increases},
           {"monitor_rejections", &s.monitor.rejections},
           {"monitor_newton_its", &s.monitor.newton_its},
           {"monitor_krylov_its", &s.monitor.krylov_its},
           {"output_count", &s.output.count},
           {"particles", &s.particles},
           {"init_seed", &s.init_seed},
           {"geom_seed", &s.geom_seed}},
          {{"positions_checksum", &s.positions_checksum},
           {"output_file", &s.output_file},
           {"ts_type", &s.ts_type}}};
}

// Rank 0 opens the file with HDF5 alone, quietly, to tell a clear story about a bad file before
// PETSc's viewer opens it on every rank.
static std::string ProbeCheckpoint(const std::string &file, PetscInt n) {
  const std::string head = "Option -restart " + file + ": ";
  if (H5Fis_hdf5(file.c_str()) <= 0) return head + "not an HDF5 file";
  QuietHdf5 quiet;
  std::string msg;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    msg = head + "the HDF5 file cannot be opened (truncated or damaged)";
  else if (H5Aexists_by_name(f, "/", "spamguv_checkpoint", H5P_DEFAULT) <= 0)
    msg = head + "not a spamguv checkpoint (no root attribute spamguv_checkpoint; an output series "
                 "or a -phi_final_view file is not one)";
  else {
    RunState s;
    const StateSlots slots = Slots(s);
    std::vector<const char *> names;
    for (const auto &e : slots.reals)
      names.push_back(e.first);
    for (const auto &e : slots.ints)
      names.push_back(e.first);
    for (const auto &e : slots.texts)
      names.push_back(e.first);
    for (const char *name : names)
      if (msg.empty() && H5Aexists_by_name(f, "/", name, H5P_DEFAULT) <= 0)
        msg = head + "the checkpoint lacks the attribute " + name +
              " (damaged, or written by another version)";
    const long long np = msg.empty() ? Hdf5DatasetSize(f, "/phi") : 0;
    if (np < 0)
      msg = head + "the checkpoint has no dataset phi";
    else if (msg.empty() && np != n)
      msg = head + "the checkpoint holds " + std::to_string(np) + " particles, this run " +
            std::to_string(n) +
            ": the geometry options (-geom_*, -spam_sigma) must be those of the checkpointed run";
  }
  if (f >= 0) H5Fclose(f);
  return msg;
}

PetscErrorCode ReadCheckpoint(const ParticleSet &ps, const std::string &file, Vec phi,
                              RunState *state) {
  MPI_Comm comm = ps.comm();
  PetscBool exists;
  PetscViewer v;
  PetscFunctionBeginUser;
  PetscCall(PetscTestFile(file.c_str(), 'r', &exists));
  PetscCheck(exists, comm, PETSC_ERR_FILE_OPEN, "Option -restart: cannot read %s", file.c_str());
  PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_UNEXPECTED,
                        [&] { return ProbeCheckpoint(file, ps.size()); }));
  PetscCall(PetscViewerHDF5Open(comm, file.c_str(), FILE_MODE_READ, &v));
  PetscInt format = 0;
  PetscCall(
      PetscViewerHDF5ReadAttribute(v, "/", "spamguv_checkpoint", PETSC_INT, nullptr, &format));
  const StateSlots slots = Slots(*state);
  for (const auto &[name, value] : slots.reals)
    PetscCall(PetscViewerHDF5ReadAttribute(v, "/", name, PETSC_REAL, nullptr, value));
  for (const auto &[name, value] : slots.ints)
    PetscCall(PetscViewerHDF5ReadAttribute(v, "/", name, PETSC_INT, nullptr, value));
  for (const auto &[name, value] : slots.texts) {
    char *text;
    PetscCall(PetscViewerHDF5ReadAttribute(v, "/", name, PETSC_STRING, nullptr, &text));
    *value = text;
    PetscCall(PetscFree(text));
  }
  PetscCall(PetscObjectSetName((PetscObject)phi, "phi"));
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode ierr = VecLoad(phi, v);
  PetscPopErrorHandler();
  PetscCall(PetscViewerDestroy(&v));
  PetscCheck(format == kFormat, comm, PETSC_ERR_FILE_UNEXPECTED,
             "Option -restart %s: checkpoint format %" PetscInt_FMT
             ", this program reads %" PetscInt_FMT,
             file.c_str(), format, kFormat);
  PetscCheck(!ierr, comm, PETSC_ERR_FILE_READ,
             "Option -restart %s: cannot read the dataset phi (truncated or damaged file)",
             file.c_str());
  {
    PetscReal norm;
    PetscCall(VecNorm(phi, NORM_INFINITY, &norm));
    PetscCheck(!PetscIsInfOrNanReal(norm), comm, PETSC_ERR_FILE_UNEXPECTED,
               "Option -restart %s: the dataset phi has values that are not finite (Inf or NaN); a "
               "checkpoint is only written from a good state",
               file.c_str());
  }
  std::string sum;
  PetscCall(PositionsChecksum(ps, &sum));
  PetscCheck(sum == state->positions_checksum, comm, PETSC_ERR_USER_INPUT,
             "Option -restart %s: the particle positions differ from the checkpointed run's "
             "(checksum %s, checkpoint %s, geometry seed %" PetscInt_FMT
             "): the geometry options (-geom_*, -spam_sigma) must be those of that run",
             file.c_str(), sum.c_str(), state->positions_checksum.c_str(), state->geom_seed);
  PetscFunctionReturn(0);
}

PetscErrorCode ApplyRunState(const RunState &state, TS ts, CompositionProblem &problem) {
  PetscFunctionBeginUser;
  PetscCall(TSSetTime(ts, state.time));
  PetscCall(TSSetStepNumber(ts, state.step));
  PetscCall(TSSetTimeStep(ts, state.dt));
  PetscCall(TSRestartStep(ts)); // multistep methods (BDF) start again from one step
  PetscCall(FitTimeSpan(ts));
  problem.RestoreStat(state.alpha, state.mean0);
  PetscFunctionReturn(0);
}

PetscErrorCode Checkpointer::Attach(TS ts, double t0) {
  PetscFunctionBeginUser;
  if (!enabled()) PetscFunctionReturn(0);
  schedule_.interval = params_.interval;
  schedule_.Advance(t0);
  PetscCall(schedule_.EndFrom(ts));
  last_ = t0;
  PetscCall(
      CheckWritable(PetscObjectComm((PetscObject)ts), params_.file + ".tmp", "-checkpoint_file"));
  PetscCall(TSMonitorSet(ts, Callback, this, nullptr));
  PetscFunctionReturn(0);
}

PetscErrorCode Checkpointer::Callback(TS ts, PetscInt, PetscReal t, Vec u, void *ctx) {
  auto *c = static_cast<Checkpointer *>(ctx);
  bool due;
  TSConvergedReason reason;
  PetscFunctionBeginUser;
  PetscCall(TSGetConvergedReason(ts, &reason));
  if (reason < 0) PetscFunctionReturn(0); // a failed run keeps its last good checkpoint
  PetscCall(c->schedule_.Due(ts, t, c->last_, &due));
  if (!due) PetscFunctionReturn(0);
  PetscCall(PetscLogEventBegin(kEvents.checkpoint, 0, 0, 0, 0));
  c->schedule_.Advance(t);
  const std::string tmp = c->params_.file + ".tmp";
  PetscCall(CheckWritable(PetscObjectComm((PetscObject)ts), tmp, "-checkpoint_file"));
  const std::string kept = access(c->params_.file.c_str(), F_OK) == 0
                               ? "the previous checkpoint " + c->params_.file + " is as it was"
                               : "there was no earlier checkpoint";
  PetscCall(GuardedWrite(PetscObjectComm((PetscObject)ts), "-checkpoint_file", tmp, kept,
                         [&]() { return c->Write(ts, u); }));
  c->last_ = t;
  PetscCall(PetscLogEventEnd(kEvents.checkpoint, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Checkpointer::Write(TS ts, Vec u) {
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  const std::string tmp = params_.file + ".tmp";
  PetscViewer v;
  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &state_.time));
  PetscCall(TSGetTimeStep(ts, &state_.dt));
  PetscCall(TSGetStepNumber(ts, &state_.step));
  state_.alpha = problem_.model().alpha();
  state_.mean0 = problem_.model().stat_reference();
  state_.monitor = monitor_.state();
  monitor_.Flush();
  state_.output = output_.cursor();
  PetscCall(PetscViewerHDF5Open(comm, tmp.c_str(), FILE_MODE_WRITE, &v));
  PetscCall(PetscObjectSetName((PetscObject)u, "phi"));
  PetscCall(VecView(u, v));
  PetscCall(PetscViewerHDF5WriteAttribute(v, "/", "spamguv_checkpoint", PETSC_INT, &kFormat));
  const StateSlots slots = Slots(state_);
  for (const auto &[name, value] : slots.reals)
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", name, PETSC_REAL, value));
  for (const auto &[name, value] : slots.ints)
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", name, PETSC_INT, value));
  for (const auto &[name, value] : slots.texts)
    PetscCall(PetscViewerHDF5WriteAttribute(v, "/", name, PETSC_STRING, value->c_str()));
  PetscCall(prov_.Write(v));
  PetscCall(PetscViewerDestroy(&v));
  PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_WRITE, [&]() -> std::string {
    if (std::rename(tmp.c_str(), params_.file.c_str()) == 0) return "";
    return "Option -checkpoint_file: cannot rename " + tmp + " to " + params_.file + ": " +
           std::strerror(errno) + "; the previous checkpoint is as it was";
  }));
  PetscFunctionReturn(0);
}

} // namespace spamguv

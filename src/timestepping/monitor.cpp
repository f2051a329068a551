#include "spamguv/timestepping/monitor.hpp"

#include "spamguv/core/checks.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace spamguv {

PetscErrorCode MonitorParams::SetFromOptions(MPI_Comm comm) {
  char buf[PETSC_MAX_PATH_LEN];
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(buf, file.c_str(), sizeof(buf)));
  PetscOptionsBegin(comm, nullptr, "Monitor", "spamguv");
  PetscCall(PetscOptionsString(
      "-mon_file", "CSV time series of energy, composition and iterations (empty: none)", nullptr,
      buf, buf, sizeof(buf), nullptr));
  PetscCall(PetscOptionsReal("-mon_progress", "Wall time between progress lines (0: none) [s]",
                             nullptr, progress_interval, &progress_interval, nullptr));
  PetscCall(PetscOptionsInt("-mon_every", "Write the time series every this many steps [-]",
                            nullptr, every, &every, nullptr));
  PetscCall(PetscOptionsReal(
      "-mon_blowup", "Stop the run when max |phi| exceeds this or phi is not finite (0: never) [-]",
      nullptr, blowup, &blowup, nullptr));
  PetscOptionsEnd();
  file = buf;
  PetscCall(CheckRange(comm, "-mon_progress", progress_interval, 0.0, INFINITY, true, false, "s"));
  PetscCall(CheckIntRange(comm, "-mon_every", every, 1, PETSC_MAX_INT));
  PetscCall(CheckRange(comm, "-mon_blowup", blowup, 0.0, INFINITY, true, false, ""));
  PetscFunctionReturn(0);
}

PetscErrorCode CheckBlowUp(TS ts, PetscInt step, PetscReal t, Vec u, double bound, bool *blown) {
  PetscReal norm;
  PetscFunctionBeginUser;
  if (bound <= 0) PetscFunctionReturn(0);
  if (*blown) { // reported already: TSStep may have taken one more step, stop again
    PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
    PetscFunctionReturn(0);
  }
  PetscCall(VecNorm(u, NORM_INFINITY, &norm));
  if (!PetscIsInfOrNanReal(norm) && norm <= bound) PetscFunctionReturn(0);
  TSType type;
  PetscReal dt;
  PetscCall(TSGetType(ts, &type));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(PetscPrintf(PetscObjectComm((PetscObject)ts),
                        "Blow-up at step %" PetscInt_FMT
                        ", t = %.6g us: max |phi| = %g %s %g; -ts_type %s, dt = %.3e us. "
                        "Remedy: a smaller -ts_dt (an explicit scheme is stable only below its "
                        "limit, see -study stiffness) or an "
                        "implicit -ts_type such as bdf\n",
                        step, (double)t, (double)norm,
                        PetscIsInfOrNanReal(norm) ? "is not finite, bound" : "exceeds the bound",
                        bound, type, (double)dt));
  PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
  *blown = true;
  PetscFunctionReturn(0);
}

static PetscErrorCode BlowUpCallback(TS ts, PetscInt step, PetscReal t, Vec u, void *ctx) {
  auto *b = static_cast<BlowUpState *>(ctx);
  return CheckBlowUp(ts, step, t, u, b->bound, &b->blown);
}

PetscErrorCode AttachBlowUpCheck(TS ts, BlowUpState *state) {
  PetscFunctionBeginUser;
  PetscCall(TSMonitorSet(ts, BlowUpCallback, state, nullptr));
  PetscFunctionReturn(0);
}

std::string DivergenceAdvice(TS ts) {
  TSConvergedReason reason;
  if (TSGetConvergedReason(ts, &reason) || reason >= 0) return "";
  std::string s = std::string("TS stopped: ") + TSConvergedReasons[reason] + ". ";
  SNES snes;
  SNESConvergedReason sr = SNES_CONVERGED_ITERATING;
  if (!TSGetSNES(ts, &snes)) SNESGetConvergedReason(snes, &sr);
  if (sr < 0) s += std::string("Last SNES reason: ") + SNESConvergedReasons[sr] + ". ";
  switch (reason) {
  case TS_DIVERGED_NONLINEAR_SOLVE:
    s += "Remedy: a smaller -ts_dt, -ts_max_snes_failures -1 with adaptive steps, or a larger "
         "-snes_max_it";
    break;
  case TS_DIVERGED_STEP_REJECTED:
    s += "Remedy: a smaller -ts_dt or -ts_adapt_dt_max, a larger -ts_max_reject, or an implicit "
         "-ts_type (bdf, beuler) "
         "with adaptive steps";
    break;
  default:
    s += "Remedy: a smaller -ts_dt or an implicit -ts_type";
    break;
  }
  return s;
}

CompositionMonitor::~CompositionMonitor() {
  if (fp_) fclose(fp_);
}

// The data rows of an earlier series (FILE.partial of an interrupted run, else FILE) before a step.
static std::vector<std::string> RowsBefore(const std::string &file, PetscInt step) {
  std::vector<std::string> rows;
  std::ifstream in(file + ".partial");
  if (!in.good()) in = std::ifstream(file);
  std::string line;
  std::getline(in, line); // the header
  while (std::getline(in, line))
    if (!line.empty() && std::atol(line.c_str()) < step) rows.push_back(line);
  return rows;
}

PetscErrorCode CompositionMonitor::Attach(TS ts, Vec phi0, const MonitorState *resume,
                                          PetscInt step) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCall(problem_.model().TotalComposition(phi0, &total0_));
  PetscCall(VecNorm(phi0, NORM_1, &scale_));
  if (scale_ == 0.0) scale_ = 1.0;
  if (resume) {
    base_ = *resume;
    total0_ = resume->total0;
    scale_ = resume->scale;
    increases_ = resume->increases;
    worst_increase_ = resume->worst_increase;
  }
  PetscCall(TSGetMaxTime(ts, &tmax_));
  PetscCall(TSGetTime(ts, &t0_)); // a restarted run's ETA counts from here
  PetscCallMPI(MPI_Comm_rank(PetscObjectComm((PetscObject)ts), &rank));
  if (!rank && !mp_.file.empty()) {
    const std::vector<std::string> rows =
        resume ? RowsBefore(mp_.file, step) : std::vector<std::string>();
    fp_ = fopen((mp_.file + ".partial").c_str(), "w");
    PetscCheck(fp_, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
               "Cannot write the monitor file %s.partial (option -mon_file)", mp_.file.c_str());
    fprintf(fp_, "step,time,dt,energy,mixing,demixing,coupling,seed_eq46,total_composition,"
                 "composition_drift,phi_min,phi_max,"
                 "alpha,rejections,newton_its,krylov_its,wall\n");
    for (const std::string &r : rows)
      fprintf(fp_, "%s\n", r.c_str());
  }
  wall0_ = last_progress_ = MPI_Wtime();
  PetscCall(TSMonitorSet(ts, Callback, this, nullptr));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionMonitor::Callback(TS ts, PetscInt step, PetscReal t, Vec u, void *ctx) {
  auto *m = static_cast<CompositionMonitor *>(ctx);
  FreeEnergy e;
  double total, pmin, pmax, dt;
  PetscInt rej, nits, kits;
  PetscFunctionBeginUser;
  PetscCall(CheckBlowUp(ts, step, t, u, m->mp_.blowup, &m->blown_));
  if (m->blown_) PetscFunctionReturn(0);
  PetscCall(m->problem_.model().Energy(u, &e));
  PetscCall(m->problem_.model().TotalComposition(u, &total));
  PetscCall(VecRange(u, &pmin, &pmax));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetStepRejections(ts, &rej));
  PetscCall(TSGetSNESIterations(ts, &nits));
  PetscCall(TSGetKSPIterations(ts, &kits));
  if (m->have_last_ && e.total() > m->last_.total()) {
    ++m->increases_;
    m->worst_increase_ =
        std::max(m->worst_increase_,
                 (e.total() - m->last_.total()) / std::max(1e-300, std::abs(m->last_.total())));
  }
  m->last_ = e;
  m->have_last_ = true;
  const double drift = std::abs(total - m->total0_) / m->scale_, now = MPI_Wtime();
  const MonitorState &b = m->base_;
  m->state_ = {
      m->total0_,         m->scale_,           m->increases_,       m->worst_increase_,
      b.rejections + rej, b.newton_its + nits, b.krylov_its + kits, b.wall + now - m->wall0_};
  const MonitorState &s = m->state_;
  if (m->fp_ && step % m->mp_.every == 0)
    fprintf(m->fp_,
            "%d,%.10g,%.6g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.3e,%.8g,%.8g,%.8g,%d,%d,%d,%.4f\n",
            (int)step, t, dt, e.total(), e.mixing, e.demixing, e.coupling, e.seed_eq46, total,
            drift, pmin, pmax, m->problem_.model().alpha(), (int)s.rejections, (int)s.newton_its,
            (int)s.krylov_its, s.wall);
  if (m->mp_.progress_interval > 0 && now - m->last_progress_ >= m->mp_.progress_interval) {
    const double frac = m->tmax_ > 0 ? t / m->tmax_ : 0.0,
                 done = m->tmax_ > m->t0_ ? (t - m->t0_) / (m->tmax_ - m->t0_) : 0.0,
                 eta = done > 0 ? (now - m->wall0_) * (1 - done) / done : 0.0;
    PetscCall(
        PetscPrintf(PetscObjectComm((PetscObject)ts),
                    "  t = %10.4f us (%5.1f%%) step %6d dt %.3e E %.6g drift %.1e ETA %.0f s\n", t,
                    100 * frac, (int)step, dt, e.total(), drift, eta));
    m->last_progress_ = now;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionMonitor::Finish() {
  PetscFunctionBeginUser;
  if (fp_) {
    const bool ok = fclose(fp_) == 0;
    fp_ = nullptr;
    PetscCheck(ok && std::rename((mp_.file + ".partial").c_str(), mp_.file.c_str()) == 0,
               PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot finish the monitor file %s",
               mp_.file.c_str());
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv

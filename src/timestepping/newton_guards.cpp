#include "spamguv/timestepping/newton_guards.hpp"

#include "spamguv/core/common.hpp"

#include <algorithm>
#include <cmath>

namespace spamguv {

PetscErrorCode ClipToRange(Vec x, PetscReal lo, PetscReal hi, bool keep_sum, PetscInt *count,
                           Vec weights) {
  PetscScalar *a;
  const PetscScalar *w = nullptr;
  PetscInt nl, local = 0, n;
  double removed[2] = {0.0, 0.0}, total[2];
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(x, &nl));
  PetscCall(VecGetSize(x, &n));
  PetscCall(VecGetArray(x, &a));
  if (weights) PetscCall(VecGetArrayRead(weights, &w));
  for (PetscInt i = 0; i < nl; ++i) {
    const PetscReal v = PetscRealPart(a[i]), wi = w ? PetscRealPart(w[i]) : 1.0;
    removed[1] += wi;
    if (v < lo || v > hi) {
      a[i] = std::min(std::max(v, lo), hi);
      removed[0] += wi * (v - PetscRealPart(a[i]));
      ++local;
    }
  }
  if (weights) PetscCall(VecRestoreArrayRead(weights, &w));
  PetscCall(VecRestoreArray(x, &a));
  const MPI_Comm comm = PetscObjectComm((PetscObject)x);
  PetscCallMPI(MPIU_Allreduce(&local, count, 1, MPIU_INT, MPI_SUM, comm));
  PetscCallMPI(MPIU_Allreduce(removed, total, 2, MPI_DOUBLE, MPI_SUM, comm));
  if (*count && keep_sum) PetscCall(VecShift(x, weights ? total[0] / total[1] : total[0] / n));
  PetscFunctionReturn(0);
}

NewtonGuards::~NewtonGuards() {
  VecDestroy(&prev_);
}

void NewtonGuards::SetConservation(bool conserve, Vec weights, double total_weight) {
  conserve_ = conserve;
  weights_ = weights;
  total_weight_ = total_weight;
}

PetscErrorCode NewtonGuards::Attach(TS ts, const ChSolverParams &params, bool solves_states) {
  SNES snes;
  PetscFunctionBeginUser;
  params_ = params;
  ts_ = ts;
  last_clipped_ = false;
  PetscCall(TSGetSNES(ts, &snes));
  if (solves_states && params_.clip_guess)
    PetscCall(SNESSetComputeInitialGuess(snes, ClipGuess, this));
  if (solves_states && (params_.newton_bound >= 0 || conserve_)) {
    SNESLineSearch ls;
    PetscCall(SNESGetLineSearch(snes, &ls));
    PetscCall(SNESLineSearchSetPostCheck(ls, PostCheck, this));
  }
  if (params_.newton_tol > 0) PetscCall(SNESSetConvergenceTest(snes, Converged, this, nullptr));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGuards::StateRange(PetscReal *lo, PetscReal *hi) const {
  Vec u;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(ts_, &u));
  PetscCall(VecRange(u, lo, hi));
  // the step's noise increment moves particles beyond that range by up to its size
  if (noise_reach_ > 0) {
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts_, &dt));
    *lo -= noise_reach_ * std::sqrt(dt);
    *hi += noise_reach_ * std::sqrt(dt);
  }
  PetscFunctionReturn(0);
}

// The BDF predictor extrapolates each particle's phi through the last order + 1 states. Where an
// interface crossed a particle in those steps, the extrapolated value lies far outside the wells
// (up to 3 |phi| for BDF2 at equal steps), and through the cubic V*' the first residual is then
// 1e4-1e9 times that of the previous state's guess: at N = 1e6 Newton then diverged from it at
// dt ~ 2-8 us. Values inside the range of the last accepted state are kept.
PetscErrorCode NewtonGuards::ClipGuess(SNES, Vec x, void *ctx) {
  auto *p = static_cast<NewtonGuards *>(ctx);
  Vec u;
  PetscReal lo, hi;
  PetscInt count;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(p->ts_, &u));
  if (u == x) PetscFunctionReturn(0);
  PetscCall(p->StateRange(&lo, &hi));
  PetscCall(ClipToRange(x, lo, hi, p->conserve_, &count, p->weights_));
  p->guess_clipped_ += count;
  if (count)
    PetscCall(PetscInfo(
        p->ts_, "Newton's initial guess clipped to [%g, %g] at %" PetscInt_FMT " particles\n",
        (double)lo, (double)hi, count));
  PetscFunctionReturn(0);
}

// After each Newton update: when the composition is conserved (CH) the iterate's sum is set to that
// of the last accepted state, which every stage must keep. GMRES keeps the mean of its right-hand
// side only as well as its residual polynomial treats the mean mode, and a sum error of round-off
// size can then grow from one Newton iteration to the next: on the shortened last step of
// smooth-static-ch it grew twelvefold per iteration, to 5.7e-8 (2.9e-11 of sum |phi0|). With
// newton_bound >= 0 the iterate is also kept within the range of the last accepted state widened by
// newton_bound of its width (at least 1) on either side, or within the physical range where that
// is wider. Far outside the wells the cubic V*' makes Newton crawl back by 2/3 per iteration; at
// N = 1e6 single particles were left at phi = -4 when the RMS test stopped. A stage whose last
// iterate was clipped has not converged. Inside the physical range the bound would stall Newton:
// in spinodal growth the same particles were clipped at every iterate, ||F|| constant to 12
// digits, until -snes_max_it (docs/performance.md).
PetscErrorCode NewtonGuards::PostCheck(SNESLineSearch, Vec, Vec, Vec w, PetscBool *,
                                       PetscBool *changed_w, void *ctx) {
  auto *p = static_cast<NewtonGuards *>(ctx);
  PetscFunctionBeginUser;
  p->last_clipped_ = false;
  if (p->params_.newton_bound >= 0) {
    PetscReal lo, hi;
    PetscInt count;
    PetscCall(p->StateRange(&lo, &hi));
    // a width below 1 (a state still close to uniform, as at the start of spinodal decomposition)
    // counts as 1, so that phi can leave it as fast as the dynamics need
    const PetscReal m = p->params_.newton_bound * std::max(hi - lo, (PetscReal)1.0);
    lo -= m;
    hi += m;
    if (p->phys_lo_ <= p->phys_hi_) { // never inside the physical range, which spinodal growth
      lo = std::min(lo, p->phys_lo_); // crosses in a few steps from a near-uniform state
      hi = std::max(hi, p->phys_hi_);
    }
    PetscCall(ClipToRange(w, lo, hi, false, &count)); // for CH the sum is set below
    p->last_clipped_ = count > 0;
    p->iterate_clipped_ += count;
    if (count) {
      *changed_w = PETSC_TRUE;
      PetscCall(PetscInfo(p->ts_,
                          "Newton iterate clipped to [%g, %g] at %" PetscInt_FMT " particles\n",
                          (double)lo, (double)hi, count));
    }
  }
  if (p->conserve_) {
    Vec u;
    PetscScalar su, sw;
    PetscCall(TSGetSolution(p->ts_, &u));
    PetscCall(WeightedSum(u, p->weights_, &su));
    PetscCall(WeightedSum(w, p->weights_, &sw));
    PetscCall(VecShift(w, (su - sw) / p->total_weight_));
    *changed_w = PETSC_TRUE;
  }
  PetscFunctionReturn(0);
}

// The update x_k - x_{k-1} of Newton's last iteration, in the TS's weighted RMS norm (or its
// largest weighted entry, -comp_newton_max_norm), is an estimate of the error left in the stage:
// below newton_tol of the error tolerance it cannot spoil the step's error estimate (the
// criterion of the BDF codes of Hindmarsh and Brown). After an iterate was clipped
// (PostCheck) the stage has not converged, however small the update.
PetscErrorCode NewtonGuards::Converged(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm,
                                       PetscReal fnorm, SNESConvergedReason *reason, void *ctx) {
  auto *p = static_cast<NewtonGuards *>(ctx);
  Vec x;
  PetscFunctionBeginUser;
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, nullptr));
  PetscCall(SNESGetSolution(snes, &x));
  if (!p->prev_) PetscCall(VecDuplicate(x, &p->prev_));
  if (it == 0)
    p->clipped_its_ = 0;
  else if (p->last_clipped_)
    ++p->clipped_its_;
  if (it > 0 && *reason == SNES_CONVERGED_ITERATING) {
    PetscReal wrms, wa, wr;
    PetscCall(TSErrorWeightedNorm(
        p->ts_, x, p->prev_, p->params_.newton_max_norm ? NORM_INFINITY : NORM_2, &wrms, &wa, &wr));
    if (wrms < p->params_.newton_tol && !p->last_clipped_)
      *reason = SNES_CONVERGED_SNORM_RELATIVE;
    else if (p->params_.newton_bound_its > 0 && p->clipped_its_ >= p->params_.newton_bound_its) {
      // Newton came back to the bound: at N = 1e6 such stages cycled, the same few particles
      // clipped every sixth iteration, ||F|| jumping 600-fold each time, until -snes_max_it
      *reason = SNES_DIVERGED_FUNCTION_DOMAIN;
      ++p->bound_failures_;
      PetscCall(PetscInfo(snes,
                          "%d Newton iterates clipped by -comp_newton_bound: the stage fails\n",
                          p->clipped_its_));
    }
  }
  PetscCall(VecCopy(x, p->prev_));
  PetscFunctionReturn(0);
}

} // namespace spamguv

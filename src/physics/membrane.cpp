#include "spamguv/physics/membrane.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/particles/kernel.hpp"
#include "spamguv/physics/probe.hpp"

#include <algorithm>
#include <cmath>

namespace spamguv {

PetscErrorCode MembraneParams::SetFromOptions(MPI_Comm comm) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Elastic membrane (Eqs 23-28)", "spamguv");
  PetscCall(PetscOptionsReal(
      "-mem_lambda0",
      "Modulus lambda0 of the plane stress P = -lambda dA/A0 (Eqs 24, 25) [m_u/us^2]", nullptr,
      lambda0, &lambda0, nullptr));
  PetscCall(PetscOptionsReal(
      "-mem_eps",
      "eps of lambda = lambda0 + (lambda0/eps) phi (Eq 25; the seed uses 10 to 100) [-]", nullptr,
      eps, &eps, nullptr));
  PetscCall(PetscOptionsReal("-mem_damping",
                             "Velocity damping rate gamma, a = ... - gamma v [1/us]", nullptr,
                             damping, &damping, nullptr));
  PetscCall(PetscOptionsReal(
      "-mem_cfl", "Substep as a fraction of sigma / c_max, c^2 = lambda rho0 / rho^2 [-]", nullptr,
      cfl, &cfl, nullptr));
  PetscCall(PetscOptionsInt("-mem_substeps",
                            "Forced substeps per coupling interval (0: from -mem_cfl) [-]", nullptr,
                            substeps, &substeps, nullptr));
  PetscCall(PetscOptionsReal(
      "-mem_rest_tol",
      "Kinetic energy per particle below which the membrane is at rest [m_u um^2/us^2]", nullptr,
      rest_tol, &rest_tol, nullptr));
  PetscCall(PetscOptionsReal(
      "-mem_wake_tol", "Stress change since rest, relative to lambda0, that wakes the membrane [-]",
      nullptr, wake_tol, &wake_tol, nullptr));
  PetscCall(PetscOptionsReal("-mem_skin", "Verlet skin of the membrane's neighbour list [sigma]",
                             nullptr, skin, &skin, nullptr));
  PetscOptionsEnd();
  PetscFunctionReturn(0);
}

PetscErrorCode MembraneParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckPositive(comm, "-mem_lambda0", lambda0, "m_u/us^2"));
  PetscCall(CheckRange(comm, "-mem_eps", eps, 1.0, INFINITY, false, false,
                       "(dimensionless; above 1 so that lambda > 0 for |phi| <= 1)"));
  PetscCall(CheckRange(comm, "-mem_damping", damping, 0.0, INFINITY, true, false, "1/us"));
  PetscCall(CheckRange(comm, "-mem_cfl", cfl, 0.0, kMembraneStableCfl, false, true,
                       "(dimensionless; the stable limit)"));
  PetscCall(CheckIntRange(comm, "-mem_substeps", substeps, 0, 100000000));
  PetscCall(
      CheckRange(comm, "-mem_rest_tol", rest_tol, 0.0, INFINITY, true, false, "m_u um^2/us^2"));
  PetscCall(
      CheckRange(comm, "-mem_wake_tol", wake_tol, 0.0, INFINITY, true, false, "(dimensionless)"));
  PetscCall(CheckRange(comm, "-mem_skin", skin, 0.0, 2.0, false, true, "sigma"));
  PetscFunctionReturn(0);
}

Membrane::~Membrane() {
  VecDestroy(&q_);
}

PetscErrorCode Membrane::KeepNeighbours() {
  bool rebuilt = false;
  PetscFunctionBeginUser;
  if (nl_.Stale(*ps_)) { // another list changed the ghost layer
    if (ps_->halo() >= nl_.reach()) PetscCall(ps_->RefreshGhosts());
    PetscCall(nl_.Build(*ps_, sigma_, mp_.skin * sigma_));
    rebuilt = true;
  } else
    PetscCall(nl_.Update(*ps_, &rebuilt));
  if (rebuilt) ++count_.builds;
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::Densities() { // Eq 21 on owned particles
  const LucyKernel w(sigma_);
  const auto &pos = ps_->pos();
  PetscFunctionBeginUser;
  rho_.resize(ps_->owned());
  for (PetscInt i = 0; i < ps_->owned(); ++i) {
    double r = ps_->mass() * w.W(0.0);
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j)
      r += ps_->mass() * w.W(ps_->Separation(pos[i], pos[*j]).norm());
    rho_[i] = r;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::Setup(ParticleSet &ps, const MembraneParams &mp, double sigma,
                               Probe *probe) {
  PetscFunctionBeginUser;
  PetscCall(RegisterLogEvents());
  PetscCall(mp.Check(ps.comm()));
  ps_ = &ps;
  mp_ = mp;
  sigma_ = sigma;
  probe_ = probe;
  if (ps.halo() >= (1.0 + mp.skin) * sigma)
    PetscCall(ps.RefreshGhosts()); // else Build makes the layer
  PetscCall(nl_.Build(ps, sigma, mp.skin * sigma));
  ++count_.builds;
  PetscCall(Densities());
  rho0_ = rho_;
  lambda_.assign(ps.owned(), mp.lambda0);
  lambda_rest_ = lambda_;
  vel_.assign(ps.owned(), Vec3::Zero());
  acc_.assign(ps.owned(), Vec3::Zero());
  PetscCall(VecDestroy(&q_));
  PetscCall(ps.CreateField("stress_over_rho2", &q_));
  have_acc_ = false;
  rest_ = false;
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::SetComposition(Vec phi) {
  PetscFunctionBeginUser;
  if (!phi) {
    lambda_.assign(ps_->owned(), mp_.lambda0);
  } else {
    const PetscScalar *a;
    PetscCall(VecGetArrayRead(phi, &a));
    for (PetscInt i = 0; i < ps_->owned(); ++i)
      lambda_[i] = mp_.Lambda(a[i]);
    PetscCall(VecRestoreArrayRead(phi, &a));
  }
  have_acc_ = false; // the forces depend on lambda
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::ComputeForces(double t) {
  const LucyKernel w(sigma_);
  const double m = ps_->mass();
  PetscScalar *q;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.membrane_forces, 0, 0, 0, 0));
  PetscCall(KeepNeighbours());
  PetscCall(Densities());
  PetscCall(VecGetArray(q_, &q));
  for (PetscInt i = 0; i < ps_->owned(); ++i) { // (P / rho^2)_i with P = -lambda (rho0/rho - 1)
    const double p = -lambda_[i] * (rho0_[i] / rho_[i] - 1.0);
    q[i] = p / (rho_[i] * rho_[i]);
  }
  PetscCall(VecRestoreArray(q_, &q));
  PetscCall(ps_->GatherScalar(q_, q_l_));
  const auto &pos = ps_->pos();
  for (PetscInt i = 0; i < ps_->owned(); ++i) { // Eq 26: grad_i W_ij = -(dW/dr / r) (r_j - r_i)
    Vec3 a = Vec3::Zero();
    for (const PetscInt *j = nl_.begin(i); j != nl_.end(i); ++j) {
      const Vec3 d = ps_->Separation(pos[i], pos[*j]);
      a += (m * (q_l_[i] + q_l_[*j]) * w.dWdr_over_r(d.norm())) * d;
    }
    acc_[i] = a;
  }
  if (probe_) PetscCall(probe_->AddForces(*ps_, t, acc_));
  ++count_.forces;
  have_acc_ = true;
  acc_time_ = t;
  PetscCall(PetscLogEventEnd(kEvents.membrane_forces, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::Substep(double t, double dt) {
  const double half =
      std::exp(-0.5 * mp_.damping * dt); // damping split symmetrically around the kicks
  PetscFunctionBeginUser;
  if (!have_acc_ || acc_time_ != t) PetscCall(ComputeForces(t));
  for (PetscInt i = 0; i < ps_->owned(); ++i) {
    vel_[i] = half * vel_[i] + 0.5 * dt * acc_[i];
    ps_->pos()[i] += dt * vel_[i];
  }
  ps_->WrapOwned();
  PetscCall(ComputeForces(t + dt));
  for (PetscInt i = 0; i < ps_->owned(); ++i)
    vel_[i] = half * (vel_[i] + 0.5 * dt * acc_[i]);
  ++count_.substeps;
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::StableStep(double cfl, double *dt) const {
  double c2 = 0.0, g;
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps_->owned(); ++i)
    c2 = std::max(c2, lambda_[i] * rho0_[i] / (rho_[i] * rho_[i]));
  PetscCallMPI(MPIU_Allreduce(&c2, &g, 1, MPI_DOUBLE, MPI_MAX, ps_->comm()));
  *dt = cfl * sigma_ / std::sqrt(g);
  // a particle pressed on a probe is a spring of stiffness k: keep omega dt at most 4 cfl
  if (probe_) *dt = std::min(*dt, 4.0 * cfl * std::sqrt(ps_->mass() / probe_->params().stiffness));
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::Advance(double t0, double t1, bool *moved) {
  PetscFunctionBeginUser;
  *moved = false;
  if (t1 <= t0) PetscFunctionReturn(0);
  const bool driven = probe_ && probe_->Moving(t0, t1);
  if (rest_ && !driven) {
    double change = 0.0, g; // largest change of the stress P = -lambda (rho0/rho - 1) since rest
    for (PetscInt i = 0; i < ps_->owned(); ++i)
      change =
          std::max(change, std::abs((lambda_[i] - lambda_rest_[i]) * (rho0_[i] / rho_[i] - 1.0)));
    PetscCallMPI(MPIU_Allreduce(&change, &g, 1, MPI_DOUBLE, MPI_MAX, ps_->comm()));
    if (g <= mp_.wake_tol * mp_.lambda0) {
      ++count_.intervals_rested;
      PetscFunctionReturn(0);
    }
  }
  PetscCall(PetscLogEventBegin(kEvents.membrane_step, 0, 0, 0, 0));
  if (!have_acc_) PetscCall(ComputeForces(t0));
  double dt_stable, dt;
  PetscCall(StableStep(kMembraneStableCfl, &dt_stable));
  PetscInt n = mp_.substeps;
  if (n > 0) {
    dt = (t1 - t0) / n;
    PetscCheck(
        dt <= dt_stable, ps_->comm(), PETSC_ERR_USER_INPUT,
        "Option -mem_substeps = %" PetscInt_FMT
        " gives a substep of %g us, above the stable limit %g us "
        "(CFL %g of sigma / c_max) of the current state: use more substeps or 0 (from -mem_cfl)",
        n, dt, dt_stable, kMembraneStableCfl);
  } else {
    PetscCall(StableStep(mp_.cfl, &dt));
    n = (PetscInt)std::ceil((t1 - t0) / dt * (1.0 - 1e-12));
    dt = (t1 - t0) / n;
  }
  for (PetscInt k = 0; k < n; ++k)
    PetscCall(Substep(t0 + k * dt, dt));
  acc_time_ = t1; // the last force evaluation was at t0 + n dt
  double kin;
  PetscCall(Energies(nullptr, &kin));
  rest_ = !driven && kin / ps_->size() < mp_.rest_tol;
  if (rest_) lambda_rest_ = lambda_;
  ++count_.intervals_moved;
  *moved = true;
  PetscCall(PetscLogEventEnd(kEvents.membrane_step, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::Energies(double *elastic, double *kinetic) const {
  double loc[2] = {0, 0}, g[2];
  const double m = ps_->mass();
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps_->owned(); ++i) {
    const double s = rho0_[i] / rho_[i] - 1.0;
    loc[0] += m * lambda_[i] / (2.0 * rho0_[i]) * s * s;
    loc[1] += 0.5 * m * vel_[i].squaredNorm();
  }
  PetscCallMPI(MPIU_Allreduce(loc, g, 2, MPI_DOUBLE, MPI_SUM, ps_->comm()));
  if (elastic) *elastic = g[0];
  if (kinetic) *kinetic = g[1];
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::Momentum(Vec3 *p) const {
  double loc[3] = {0, 0, 0}, g[3];
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < ps_->owned(); ++i)
    for (int d = 0; d < 3; ++d)
      loc[d] += ps_->mass() * vel_[i][d];
  PetscCallMPI(MPIU_Allreduce(loc, g, 3, MPI_DOUBLE, MPI_SUM, ps_->comm()));
  *p = Vec3(g[0], g[1], g[2]);
  PetscFunctionReturn(0);
}

PetscErrorCode Membrane::MeanRadius(double *r) const {
  Vec3 c;
  double loc = 0.0, g;
  PetscFunctionBeginUser;
  PetscCall(ps_->Centroid(&c));
  for (PetscInt i = 0; i < ps_->owned(); ++i)
    loc += (ps_->pos()[i] - c).norm();
  PetscCallMPI(MPIU_Allreduce(&loc, &g, 1, MPI_DOUBLE, MPI_SUM, ps_->comm()));
  *r = g / ps_->size();
  PetscFunctionReturn(0);
}

} // namespace spamguv

#include "spamguv/physics/thermal_noise.hpp"

#include <cmath>

#include "spamguv/core/checks.hpp"
#include "spamguv/core/common.hpp"

namespace spamguv {

PetscErrorCode NoiseParams::SetFromOptions(MPI_Comm comm) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Thermal noise of the composition dynamics", nullptr);
  PetscCall(PetscOptionsReal("-comp_noise_kT",
                             "k_B T of the composition noise, in units of zeta^2/2 (0: none) [-]",
                             nullptr, kT, &kT, nullptr));
  PetscCall(PetscOptionsInt("-comp_noise_seed", "Seed of the composition noise's generator [-]",
                            nullptr, seed, &seed, nullptr));
  PetscOptionsEnd();
  PetscCall(Check(comm));
  PetscFunctionReturn(0);
}

PetscErrorCode NoiseParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-comp_noise_kT", kT, 0.0, INFINITY, true, false, "(0: no noise)"));
  PetscCall(CheckIntRange(comm, "-comp_noise_seed", seed, 0, PETSC_MAX_INT));
  PetscFunctionReturn(0);
}

double GaussianDeviate(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  // u1 in (0, 1] keeps the logarithm finite
  const double u1 = ((Hash64(seed, stream, 2 * index) >> 11) + 1) * 0x1.0p-53;
  const double u2 = (Hash64(seed, stream, 2 * index + 1) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

PetscErrorCode ThermalNoise::SetupConserved(Mat lap, Vec areas, double kT, double mobility,
                                            std::uint64_t seed) {
  MPI_Comm comm = PetscObjectComm((PetscObject)lap);
  Mat k, kt;
  PetscInt end;
  PetscFunctionBeginUser;
  PetscCheck(areas, comm, PETSC_ERR_USER_INPUT,
             "-comp_noise_kT with Cahn-Hilliard dynamics needs a W-symmetric Laplacian: use "
             "-spam_laplacian cotangent");
  conserved_ = true;
  project_ = false;
  strength_ = 2.0 * kT * mobility;
  seed_ = seed;
  PetscCall(MatGetSize(lap, &n_, nullptr));
  // K = -W L, made exactly symmetric as (K + K^T) / 2 after measuring how far from it it is
  PetscCall(MatDuplicate(lap, MAT_COPY_VALUES, &k));
  PetscCall(MatDiagonalScale(k, areas, nullptr));
  PetscCall(MatScale(k, -1.0));
  PetscCall(MatTranspose(k, MAT_INITIAL_MATRIX, &kt));
  PetscReal knorm, dnorm;
  PetscCall(MatNorm(k, NORM_FROBENIUS, &knorm));
  PetscCall(MatAXPY(kt, -1.0, k, DIFFERENT_NONZERO_PATTERN));
  PetscCall(MatNorm(kt, NORM_FROBENIUS, &dnorm));
  PetscCheck(dnorm <= 1e-10 * knorm, comm, PETSC_ERR_USER_INPUT,
             "-comp_noise_kT with Cahn-Hilliard dynamics needs a W-symmetric Laplacian (W L "
             "differs from its transpose by %g relative): use -spam_laplacian cotangent",
             (double)(dnorm / knorm));
  PetscCall(MatAXPY(kt, 2.0, k, DIFFERENT_NONZERO_PATTERN)); // K^T + K
  PetscCall(MatScale(kt, 0.5));
  PetscCall(MatGetOwnershipRange(kt, &start_, &end));
  row_.assign(1, 0);
  col_.clear();
  root_.clear();
  PetscInt positive = 0;
  double worst = 0.0;
  for (PetscInt i = start_; i < end; ++i) {
    PetscInt nc;
    const PetscInt *cols;
    const PetscScalar *vals;
    PetscCall(MatGetRow(kt, i, &nc, &cols, &vals));
    double diag = 0.0;
    for (PetscInt c = 0; c < nc; ++c)
      if (cols[c] == i) diag = PetscRealPart(vals[c]);
    for (PetscInt c = 0; c < nc; ++c) {
      const double v = PetscRealPart(vals[c]);
      if (cols[c] == i || v == 0.0) continue;
      if (v > 1e-12 * std::abs(diag)) { // a negative edge weight: no real D with D D^T = K
        ++positive;
        worst = std::max(worst, v / std::abs(diag));
        continue;
      }
      if (v > 0.0) continue; // a right angle's weight, zero up to rounding
      col_.push_back(cols[c]);
      root_.push_back(std::sqrt(-v));
    }
    row_.push_back((PetscInt)col_.size());
    PetscCall(MatRestoreRow(kt, i, &nc, &cols, &vals));
  }
  PetscCall(MatDestroy(&k));
  PetscCall(MatDestroy(&kt));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &positive, 1, MPIU_INT, MPI_SUM, comm));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, comm));
  PetscCheck(positive == 0, comm, PETSC_ERR_USER_INPUT,
             "-comp_noise_kT with Cahn-Hilliard dynamics needs non-negative edge weights of the "
             "Laplacian (a Delaunay triangulation): %" PetscInt_FMT
             " edges have K_ij > 0, up to %g of K_ii",
             positive / 2, worst);
  const PetscScalar *w;
  PetscInt nl;
  PetscCall(VecGetLocalSize(areas, &nl));
  PetscCall(VecGetArrayRead(areas, &w));
  inv_area_.resize(nl);
  for (PetscInt r = 0; r < nl; ++r)
    inv_area_[r] = 1.0 / PetscRealPart(w[r]);
  PetscCall(VecRestoreArrayRead(areas, &w));
  PetscFunctionReturn(0);
}

PetscErrorCode ThermalNoise::SetupLocal(Vec areas, double kT, double gamma, bool project,
                                        std::uint64_t seed) {
  const PetscScalar *w;
  PetscInt nl, end;
  PetscFunctionBeginUser;
  conserved_ = false;
  project_ = project;
  strength_ = 2.0 * kT * gamma;
  seed_ = seed;
  PetscCall(VecGetSize(areas, &n_));
  PetscCall(VecGetOwnershipRange(areas, &start_, &end));
  PetscCall(VecGetLocalSize(areas, &nl));
  PetscCall(VecGetArrayRead(areas, &w));
  area_.resize(nl);
  inv_area_.resize(nl);
  for (PetscInt r = 0; r < nl; ++r) {
    area_[r] = PetscRealPart(w[r]);
    inv_area_[r] = 1.0 / area_[r];
  }
  PetscCall(VecRestoreArrayRead(areas, &w));
  PetscScalar total;
  PetscCall(VecSum(areas, &total));
  total_area_ = PetscRealPart(total);
  PetscFunctionReturn(0);
}

PetscErrorCode ThermalNoise::Increment(PetscInt step, double dt, Vec eta) const {
  PetscScalar *e;
  PetscInt nl;
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(eta, &nl));
  PetscCheck((size_t)nl == inv_area_.size(), PetscObjectComm((PetscObject)eta), PETSC_ERR_ARG_SIZ,
             "The noise was set up for another layout");
  const double amp = std::sqrt(strength_ * dt);
  const auto stream = (std::uint64_t)step;
  PetscCall(VecGetArray(eta, &e));
  if (conserved_) {
    // edge (a, b), a < b, adds +root xi to a and -root xi to b: sum_i W_i eta_i = 0
    const auto n = (std::uint64_t)n_;
    for (PetscInt r = 0; r < nl; ++r) {
      const PetscInt i = start_ + r;
      double acc = 0.0;
      for (PetscInt c = row_[r]; c < row_[r + 1]; ++c) {
        const PetscInt j = col_[c];
        const std::uint64_t a = std::min(i, j), b = std::max(i, j);
        const double xi = GaussianDeviate(seed_, stream, a * n + b);
        acc += (i < j ? root_[c] : -root_[c]) * xi;
      }
      e[r] = amp * inv_area_[r] * acc;
    }
  } else {
    double sum = 0.0;
    for (PetscInt r = 0; r < nl; ++r) {
      e[r] = amp * std::sqrt(inv_area_[r]) * GaussianDeviate(seed_, stream, start_ + r);
      sum += area_[r] * e[r];
    }
    if (project_) {
      PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_DOUBLE, MPI_SUM,
                                 PetscObjectComm((PetscObject)eta)));
      for (PetscInt r = 0; r < nl; ++r)
        e[r] -= sum / total_area_;
    }
  }
  PetscCall(VecRestoreArray(eta, &e));
  PetscFunctionReturn(0);
}

} // namespace spamguv

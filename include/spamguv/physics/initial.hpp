// Initial compositions: seeded uniform random in [-1, 1] with zero mean (the seed's), a constant
// plus seeded noise, an analytic expression of x, y, z, theta, phi (muparser), or the "phi"
// dataset of an HDF5 file written by an earlier run.
#pragma once

#include "spamguv/particles/particles.hpp"

namespace spamguv {

enum class InitialType { Random, Noise, Expression, File };

struct InitialParams {
  InitialType type = InitialType::Random;
  PetscInt seed = 1;      ///< seed of the random values [-]
  double mean = 0.0;      ///< constant of the noise type [-]
  double amplitude = 1.0; ///< noise amplitude: values in mean +- amplitude [-]
  /// > 0: the random and noise values are instead a seeded Gaussian random field with covariance
  /// exp(-d^2 / (2 l^2)) (d the distance in space) and the variance amplitude^2 / 3 of the
  /// uniform values; the same field at every N [um]
  double correlation_length = 0.0;
  std::string expression; ///< phi(x, y, z, theta, phi); x, y, z in um, angles in rad
  std::string
      file; ///< HDF5 file with a dataset "phi" of the same N (e.g. from -phi_final_view hdf5:F)

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// Fills phi on the owned particles. Values depend only on (seed, lattice site, position), so they
/// are the same on any number of ranks and in either -geom_order; the random type then has its
/// mean removed exactly. The file type reads phi by global index: the file must come from a run
/// in the same -geom_order.
/// With a correlation length they depend on (seed, position) alone.
PetscErrorCode SetInitialComposition(const ParticleSet &ps, const InitialParams &ip, Vec phi);

/// The unit-variance random field of SetInitialComposition at x: sqrt(2/K) sum_k cos(k_k . x +
/// theta_k) over K = kRandomFieldModes wave vectors k_k ~ N(0, I / l^2) and phases theta_k ~
/// U(0, 2 pi) drawn from the seed (random Fourier features of the squared-exponential covariance).
constexpr int kRandomFieldModes = 512;
class RandomField {
public:
  RandomField(std::uint64_t seed, double length);
  double operator()(const Vec3 &x) const;

private:
  std::vector<Vec3> k_;
  std::vector<double> theta_;
};

} // namespace spamguv

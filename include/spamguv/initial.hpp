// Initial compositions: seeded uniform random in [-1, 1] with zero mean (the seed's), a constant
// plus seeded noise, an analytic expression of x, y, z, theta, phi (muparser), or the "phi"
// dataset of an HDF5 file written by an earlier run.
#pragma once

#include "spamguv/particles.hpp"

namespace spamguv {

enum class InitialType { Random, Noise, Expression, File };

struct InitialParams {
  InitialType type = InitialType::Random;
  PetscInt seed = 1;          ///< seed of the random values [-]
  double mean = 0.0;          ///< constant of the noise type [-]
  double amplitude = 1.0;     ///< noise amplitude: values in mean +- amplitude [-]
  std::string expression;     ///< phi(x, y, z, theta, phi); x, y, z in um, angles in rad
  std::string file;           ///< HDF5 file with a dataset "phi" of the same N (e.g. from -phi_final_view hdf5:F)

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// Fills phi on the owned particles. Values depend only on (seed, global index, position), so they
/// are the same on any number of ranks; the random type then has its mean removed exactly.
PetscErrorCode SetInitialComposition(const ParticleSet &ps, const InitialParams &ip, Vec phi);

} // namespace spamguv

// Reference-state regression checks of a composition run, after libCEED's
// -compare_final_state_filename: the final phi and free energy of a run against those stored in
// an HDF5 reference file, to a stated relative tolerance. A reference holds the dataset /phi (the
// layout of -phi_final_view hdf5:FILE) and root attributes: free_energy, time, particles and the
// provenance of the run that wrote it (its whole options database, so the file records how it was
// made). The program writes it on purpose with -compare_final_state_write, never as a side effect
// of a comparison. The particles are matched by global index, which is the same on any number of
// ranks; positions are not compared (on a moving membrane they differ at round-off between rank
// counts, and phi and F already show any change of the geometry).
#pragma once

#include "spamguv/particles/particles.hpp"

#include <string>

namespace spamguv {

struct CompareStateParams {
  std::string file;   ///< reference file ("" for no comparison)
  double rtol = 1e-8; ///< allowed relative difference of phi (2-norm) and of F [-]
  bool write = false; ///< write the reference instead of comparing with it
  PetscErrorCode SetFromOptions(MPI_Comm comm);
};

/// What a run's final state is compared with. Collective throughout.
class FinalStateComparison {
public:
  /// Reads -compare_final_state*, and before anything is built checks that the reference can be
  /// read (or, with -compare_final_state_write, that it can be written), failing naming the option.
  PetscErrorCode SetFromOptions(MPI_Comm comm);
  bool enabled() const { return !p_.file.empty(); }
  /// At the end of the run: writes the reference, or compares phi, the free energy F and the time
  /// t [us] with it and prints the differences. A difference beyond the tolerance is not raised
  /// here but by Verdict, so that the caller can free its objects first.
  PetscErrorCode Run(const ParticleSet &ps, Vec phi, double energy, double time);
  /// Fails with PETSC_ERR_NOT_CONVERGED when Run found the final state beyond the tolerance.
  PetscErrorCode Verdict(MPI_Comm comm) const;

private:
  PetscErrorCode Write(const ParticleSet &ps, Vec phi, double energy, double time) const;
  PetscErrorCode Compare(const ParticleSet &ps, Vec phi, double energy, double time);

  CompareStateParams p_;
  std::string mismatch_; ///< the error message of a final state beyond the tolerance
};

} // namespace spamguv

// Fixed-radius neighbour search with a cell list (O(N)), kept as a Verlet list with a skin: it is
// rebuilt only once some particle has moved more than half the skin since the last build.
#pragma once

#include "spamguv/particles/particles.hpp"

namespace spamguv {

class NeighbourList {
public:
  /// Neighbours of every owned particle within cutoff + skin, in CSR form over local indices
  /// (owned then ghosts), each row sorted by global index so that every sum over neighbours is
  /// taken in the same order on any number of ranks. The ghost layer is widened first if it does
  /// not reach cutoff + skin (which makes lists built earlier on it Stale()). Collective.
  PetscErrorCode Build(ParticleSet &ps, double cutoff, double skin);
  /// True on every rank when the largest displacement since the last build exceeds skin / 2.
  PetscErrorCode NeedsRebuild(const ParticleSet &ps, bool *rebuild) const;
  /// Rebuilds (ghost layer included) when needed; *rebuilt tells whether it did. Collective.
  PetscErrorCode Update(ParticleSet &ps, bool *rebuilt);

  double cutoff() const { return cutoff_; }
  double reach() const { return cutoff_ + skin_; }
  PetscInt rows() const { return (PetscInt)offset_.size() - 1; }
  const PetscInt *begin(PetscInt i) const { return index_.data() + offset_[i]; }
  const PetscInt *end(PetscInt i) const { return index_.data() + offset_[i + 1]; }
  PetscInt count(PetscInt i) const { return offset_[i + 1] - offset_[i]; }
  PetscInt pairs() const { return (PetscInt)index_.size(); }
  PetscInt builds() const { return builds_; }
  /// True when the ghost layer changed since this list was built.
  bool Stale(const ParticleSet &ps) const { return epoch_ != ps.epoch(); }

private:
  double cutoff_ = 0.0, skin_ = 0.0;
  std::vector<PetscInt> offset_{0}, index_;
  std::vector<Vec3> reference_;
  PetscInt builds_ = 0, epoch_ = -1;
};

} // namespace spamguv

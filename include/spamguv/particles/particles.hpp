// A distributed set of SPAM particles: each rank owns a contiguous block of global indices and
// holds copies (ghosts) of the particles of other ranks that lie within a halo distance of its own.
#pragma once

#include "spamguv/core/common.hpp"

namespace spamguv {

/// Periodicity of the embedding space (used by the flat patch): x and y wrap with these lengths.
struct Periodicity {
  bool on = false;
  double lx = 0.0, ly = 0.0; // [um]
};

class ParticleSet {
public:
  ParticleSet() = default;
  ParticleSet(const ParticleSet &) = delete;
  ParticleSet &operator=(const ParticleSet &) = delete;
  ~ParticleSet();

  /// Creates storage for n_global particles split over comm by PETSc's default ownership.
  PetscErrorCode Create(MPI_Comm comm, PetscInt n_global, double mass, Periodicity periodic);

  MPI_Comm comm() const { return comm_; }
  PetscInt size() const { return n_global_; }
  PetscInt owned() const { return rend_ - rstart_; }
  PetscInt begin() const { return rstart_; }
  PetscInt end() const { return rend_; }
  PetscInt ghosts() const { return (PetscInt)ghost_gid_.size(); }
  /// Owned particles then ghosts.
  PetscInt local() const { return owned() + ghosts(); }
  double mass() const { return mass_; } // [m_u]
  const Periodicity &periodicity() const { return periodic_; }

  /// Positions of owned and ghost particles (owned first) [um]; valid after RefreshGhosts().
  std::vector<Vec3> &pos() { return pos_; }
  const std::vector<Vec3> &pos() const { return pos_; }
  /// Global index of a local (owned or ghost) particle.
  PetscInt gid(PetscInt local_index) const {
    return local_index < owned() ? rstart_ + local_index : ghost_gid_[local_index - owned()];
  }
  /// Initial lattice site of owned particle i: its global index, unless the vesicle was built
  /// in another order (-geom_order). Seeded per-particle random values use it, so that they do not
  /// depend on the order.
  PetscInt site(PetscInt i) const { return site_.empty() ? rstart_ + i : site_[i]; }
  void SetSites(std::vector<PetscInt> sites) { site_ = std::move(sites); }
  /// Separation r_j - r_i with the minimum-image convention where the space is periodic.
  Vec3 Separation(const Vec3 &ri, const Vec3 &rj) const;
  /// Wraps owned positions back into the periodic box.
  void WrapOwned();

  /// Decides which particles of other ranks each rank needs (those within halo of its own
  /// particles' bounding box) and builds the scatters. Collective.
  PetscErrorCode BuildGhostLayer(double halo);
  /// Removes the ghost layer: the owned particles only, as after Create. Collective.
  PetscErrorCode DropGhostLayer();
  /// Halo of the current ghost layer [um] and a counter that changes whenever the layer does.
  double halo() const { return halo_; }
  PetscInt epoch() const { return epoch_; }
  /// Copies the owned positions to the ghost copies on other ranks. Collective.
  PetscErrorCode RefreshGhosts();
  /// Owned-plus-ghost values of a per-particle scalar field (layout of FieldVec()). Collective.
  PetscErrorCode GatherScalar(Vec field, std::vector<double> &local_values) const;
  /// Same for a 3-vector field with block size 3.
  PetscErrorCode GatherVector(Vec field, std::vector<Vec3> &local_values) const;

  /// A new per-particle scalar field (one entry per owned particle) with the given name.
  PetscErrorCode CreateField(const char name[], Vec *v) const;
  /// A new per-particle 3-vector field (block size 3).
  PetscErrorCode CreateVectorField(const char name[], Vec *v) const;
  /// Copies owned positions into a block-size-3 Vec and back.
  PetscErrorCode PositionsToVec(Vec x) const;
  PetscErrorCode PositionsFromVec(Vec x);

  /// Centroid of all particles (collective) [um].
  PetscErrorCode Centroid(Vec3 *c) const;

private:
  PetscErrorCode DestroyScatters();

  MPI_Comm comm_ = MPI_COMM_NULL;
  PetscInt n_global_ = 0, rstart_ = 0, rend_ = 0;
  double mass_ = 1.0, halo_ = -1.0;
  PetscInt epoch_ = 0;
  Periodicity periodic_;
  std::vector<Vec3> pos_;
  std::vector<PetscInt> site_; // empty: the global index
  std::vector<PetscInt> ghost_gid_;
  Vec template1_ = nullptr, template3_ = nullptr; // layouts of scalar and vector fields
  Vec ghost1_ = nullptr, ghost3_ = nullptr;       // sequential ghost buffers
  VecScatter scatter1_ = nullptr, scatter3_ = nullptr;
};

} // namespace spamguv

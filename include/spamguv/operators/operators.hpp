// SPAM operators on the membrane assembled as sparse parallel PETSc matrices (MATAIJ): density
// (Eq 21), in-plane gradient (Eq 34), divergence (Eq 38), the seed's two-step Laplacian, a direct
// pairwise (Brookshaw) Laplacian, a consistency-corrected (local least squares) Laplacian and the
// cotangent Laplacian of the particles' triangulation with its lumped areas.
#pragma once

#include "spamguv/geometry/geometry.hpp"
#include "spamguv/operators/curvature.hpp"
#include "spamguv/particles/neighbours.hpp"

#include <petscmat.h>

namespace spamguv {

enum class LaplacianType { Seed, Brookshaw, Corrected, Cotangent };
enum class NormalSource { Fit, Exact };
const std::vector<std::string> &LaplacianNames();

struct SpamParams {
  double sigma = 1.0; ///< kernel cutoff sigma [um]
  LaplacianType laplacian = LaplacianType::Seed;
  double corrected_support = 0.0; ///< support radius of the corrected operator [sigma]; 0: by count
  double corrected_neighbours = 30.0;       ///< mean neighbour count in that support [-]
  PetscInt corrected_degree = 4;            ///< polynomial degree of the corrected operator [-]
  double skin = 0.3;                        ///< Verlet skin of the neighbour lists [sigma]
  NormalSource normals = NormalSource::Fit; ///< local normals: quadric fit or the ideal shape's

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// The membrane as the operators see it: particles, neighbour lists, densities, normals and the
/// assembled matrices. Rows are owned particles; column indices are global particle indices.
class SpamSurface {
public:
  /// Neighbours within sigma that every particle needs under the kernel Laplacians (seed,
  /// brookshaw): Setup refuses a vesicle with fewer. (A jittered lattice at rho* = 2 has particles
  /// with one; the corrected and cotangent operators have supports of their own.)
  static constexpr PetscInt kMinNeighbours = 1;
  SpamSurface() = default;
  SpamSurface(const SpamSurface &) = delete;
  SpamSurface &operator=(const SpamSurface &) = delete;
  ~SpamSurface();

  /// Builds neighbour lists, densities and normals (and curvature when curv != nullptr).
  /// geom supplies exact normals when params.normals == Exact.
  PetscErrorCode Setup(ParticleSet &ps, const SpamParams &params, const GeometryParams &geom,
                       const CurvatureParams *curv);

  /// For a moving membrane, before Setup: keep what a refill of the Laplacian needs (the pattern
  /// of pairs closer than sigma, and the seed Laplacian's gradient and divergence factors).
  void EnableRefill() { refill_ = true; }
  /// After particles moved: refreshes ghosts, rebuilds the lists when needed, and recomputes
  /// densities, normals and curvature in place; *pattern_changed tells whether the pairs closer
  /// than sigma differ from those of the last assembled Laplacian. Collective.
  PetscErrorCode Refresh(const GeometryParams &geom, const CurvatureParams *curv,
                         bool *pattern_changed);

  /// Assembles a Laplacian of the given type (caller destroys it). The cotangent Laplacian also
  /// sets lumped_areas().
  PetscErrorCode AssembleLaplacian(LaplacianType type, Mat *lap) const;
  /// The particle weights W_i [um^2] of the last assembled Laplacian when they are not uniform
  /// (the cotangent Laplacian's lumped areas, W L symmetric); nullptr: every particle weighs A/N.
  Vec lumped_areas() const { return lumped_; }
  /// New values of a seed or Brookshaw Laplacian assembled here, on its pattern (after a Refresh
  /// that kept the pattern). Collective.
  PetscErrorCode RefillLaplacian(LaplacianType type, Mat lap) const;
  /// Density matrix with entries m W_ij (Eq 21): rho = W 1.
  PetscErrorCode AssembleDensity(Mat *w) const;
  /// Gradient (Eq 34) projected on the tangent plane at each row particle: 3N x N, row 3i+d.
  PetscErrorCode AssembleGradient(Mat *g) const;
  /// Corrected gradient from the local least-squares fit (exact for linear fields): 3N x N.
  PetscErrorCode AssembleCorrectedGradient(Mat *g) const;
  /// Divergence (Eq 38) with kernel gradients projected by the pair-averaged normal: N x 3N.
  PetscErrorCode AssembleDivergence(Mat *d) const;

  const ParticleSet &particles() const { return *ps_; }
  const SpamParams &params() const { return params_; }
  const NeighbourList &neighbours() const { return nl_; }
  double corrected_support() const { return support_; } ///< [um]
  Vec density() const { return rho_; }                  ///< rho_i [m_u/um^2]
  Vec normals() const { return normal_; }               ///< outward unit normals, block size 3
  Vec curvature() const { return h_; }                  ///< H_i [1/um] (nullptr without curvature)
  const CurvatureReport &curvature_report() const { return curv_report_; }
  /// Area weights V_i = m / rho_i [um^2] (owned).
  const std::vector<double> &areas() const { return area_; }
  /// Smallest neighbour count within radius [um] over all particles (collective).
  PetscErrorCode MinNeighbours(double radius, PetscInt *min) const;
  /// True when every particle has enough neighbours for the corrected operator (collective).
  PetscErrorCode CorrectedAvailable(bool *ok) const;
  /// Mean, minimum and maximum neighbour count within sigma.
  PetscErrorCode NeighbourStats(double *mean, PetscInt *min, PetscInt *max) const;

private:
  PetscErrorCode ComputeFields(const GeometryParams &geom, const CurvatureParams *curv);
  PetscErrorCode FillGradient(Mat g) const;
  PetscErrorCode FillDivergence(Mat d) const;
  PetscErrorCode FillBrookshaw(Mat l) const;
  PetscErrorCode Assembled(PetscInt row_dof, PetscInt col_dof,
                           PetscErrorCode (SpamSurface::*fill)(Mat) const, const char name[],
                           Mat *out) const;
  void SigmaPattern(std::vector<PetscInt> &offset, std::vector<PetscInt> &gid) const;
  PetscErrorCode Preallocated(PetscInt row_dof, PetscInt col_dof, double radius, Mat *a) const;
  PetscErrorCode CorrectedWeights(PetscInt i, std::vector<PetscInt> &cols, std::vector<double> &lap,
                                  std::vector<Vec3> &grad) const;

  ParticleSet *ps_ = nullptr;
  SpamParams params_;
  NeighbourList nl_, nl_wide_;
  Vec rho_ = nullptr, normal_ = nullptr, h_ = nullptr;
  double support_ = 0.0, fit_radius_ = 0.0; // corrected operator's support, local fits [um]
  bool refill_ = false;
  mutable std::vector<PetscInt> pattern_offset_,
      pattern_gid_;                       // pairs closer than sigma at the last assembly
  mutable Mat g_ = nullptr, d_ = nullptr; // factors of the seed Laplacian, kept for refills
  mutable Vec lumped_ = nullptr;          // lumped areas of the cotangent Laplacian
  std::vector<double> rho_l_, area_;
  std::vector<Vec3> normal_l_;
  CurvatureReport curv_report_;
};

} // namespace spamguv

// Curvature of the membrane: the seed's density-Laplacian estimator H = Omega lap(rho) (Eq 45,
// with a wider kernel sigma_c) and a geometric estimator from a weighted local quadric fit, which
// also provides the local normals used to project gradients onto the tangent plane.
#pragma once

#include "spamguv/particles/neighbours.hpp"

namespace spamguv {

enum class CurvatureEstimator { Density, Quadric };

struct CurvatureParams {
  CurvatureEstimator estimator = CurvatureEstimator::Density;
  double width = 3.0; ///< sigma_c / sigma, kernel width of the estimators [-]
  double omega = 0.0; ///< Omega of H = Omega lap(rho) [um^4/m_u]; 0 calibrates it by Eq 45

  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm) const;
};

/// Per-particle result of the weighted quadric fit z = c0 + c1 x + c2 y + c3 x^2 + c4 xy + c5 y^2
/// in a local frame from principal component analysis of the neighbourhood.
struct LocalSurface {
  Vec3 normal;       ///< outward unit normal
  double mean = 0.0; ///< sum of principal curvatures (-2/R on a sphere of radius R) [1/um]
};

/// Fits the local surface of every owned particle from its neighbours within radius [um] of list
/// nl. Normals point away from the centroid on closed shapes, along +z on a periodic patch.
PetscErrorCode FitLocalSurfaces(const ParticleSet &ps, const NeighbourList &nl, double radius,
                                std::vector<LocalSurface> &fit);

struct CurvatureReport {
  double mean_lap_rho = 0.0;    ///< <lap rho> over particles [m_u/um^4]
  double omega = 0.0;           ///< Omega used [um^4/m_u]
  double apparent_radius = 0.0; ///< -2/<lap rho> with Omega = 1 um^4/m_u (seed's diagnostic) [um]
  double mean_h = 0.0, min_h = 0.0, max_h = 0.0, rms_dev_h = 0.0; ///< statistics of H [1/um]
};

/// Computes H on owned particles into the scalar field Vec h. radius [um] is sigma_c; fit gives
/// the quadric estimate; equivalent_radius [um] calibrates Omega when params.omega == 0.
PetscErrorCode ComputeCurvature(const ParticleSet &ps, const NeighbourList &nl, double radius,
                                const CurvatureParams &params, const std::vector<LocalSurface> &fit,
                                double equivalent_radius, Vec h, CurvatureReport *report);

} // namespace spamguv

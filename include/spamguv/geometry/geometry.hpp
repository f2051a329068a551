// Vesicle construction (seed, "Composition dynamics of GUVs: static membrane"): N particles on a
// sphere, an ellipsoid or a flat periodic patch, annealed with the repulsive SPAM pressure
// P = a rho^2 I (Eq 43) under the surface constraint.
#pragma once

#include "spamguv/particles/particles.hpp"

namespace spamguv {

enum class Shape { Sphere, Ellipsoid, Patch };
enum class Surface { Smooth, Rough, Raw };
/// Global order of the particles on closed shapes: lattice (the Fibonacci lattice's index, which
/// runs from pole to pole at the golden angle, so that successive particles lie far apart) or
/// bands (the lattice cut into latitude bands of BandSize(N, band_rows) consecutive sites, each
/// ordered by azimuth, so that neighbours lie close in index). The patch's lattice is row by row in
/// both.
enum class ParticleOrder { Lattice, Bands };

struct GeometryParams {
  Shape shape = Shape::Sphere;
  double radius = 12.6;              ///< sphere radius R [um]
  Vec3 axes = Vec3(12.6, 12.6, 9.0); ///< ellipsoid semi-axes [um]
  double patch_side = 24.0;          ///< flat patch side length L [um]
  double rho_star = 2.0;             ///< reduced density N sigma^2 / A (Eq 44) [-]
  PetscInt n_particles = 0;          ///< N; 0 means from rho_star [-]
  PetscInt seed = 1;                 ///< seed of the initial random placement [-]
  double jitter = 1.0;               ///< random displacement of the initial lattice [spacing]
  Surface surface = Surface::Smooth; ///< annealing preset
  ParticleOrder order = ParticleOrder::Lattice; ///< global order of the particles
  double band_rows = 4.0; ///< height of a band of the band order [rows of particles at the equator]
  double anneal_a = 5.0;  ///< pressure constant a of Eq 43 [um^4/(m_u us^2)]
  PetscInt anneal_steps = 3000; ///< annealing steps [-]
  double anneal_cfl = 0.05;     ///< step as a fraction of sigma^2/sqrt(a m) [-]
  double anneal_damping = 2.0;  ///< velocity damping rate [1/us]
  double constraint_tol = 1e-9; ///< allowed distance off the surface before projection [um]
  PetscInt bumps = 0;           ///< seeded Gaussian dents and bulges added after the anneal [-]
  double bump_amplitude = 0.15; ///< largest height of a bump [um]
  double bump_width = 1.5;      ///< standard deviation of a bump [um]
  /// Directory of the annealed-vesicle cache (geometry_cache.hpp); "" for none. Empty unless
  /// set here or by SetFromOptions (-geom_cache, whose default comes from the environment).
  std::string cache;

  /// Reads -geom_* options (after the preset chosen by -geom_surface); sigma [um] is the kernel
  /// cutoff the density refers to.
  PetscErrorCode SetFromOptions(MPI_Comm comm);
  PetscErrorCode Check(MPI_Comm comm, double sigma) const;
  /// Nominal surface area A [um^2] and the particle count it implies.
  double Area() const;
  PetscInt ParticleCount(double sigma) const;
  /// Radius of the sphere of equal area [um].
  double EquivalentRadius() const;
};

/// Option names of the shapes, surface presets and orders, in the order of their enums.
const std::vector<std::string> &ShapeNames();
const std::vector<std::string> &SurfaceNames();
const std::vector<std::string> &OrderNames();

/// Sites per latitude band of the band order: about `rows` rows of particles at the equator.
PetscInt BandSize(PetscInt n, double rows);

/// Exact outward unit normal of the ideal surface nearest to x.
Vec3 SurfaceNormal(const GeometryParams &g, const Vec3 &x);
/// Projects x onto the ideal surface (radially for sphere and ellipsoid, z = 0 for the patch).
Vec3 ProjectToSurface(const GeometryParams &g, const Vec3 &x);
/// Normal displacement of the seeded dents and bulges at x (rough surfaces) [um].
double SurfaceBumps(const GeometryParams &g, const Vec3 &x);
/// Signed distance-like measure of x from the ideal surface [um].
double SurfaceOffset(const GeometryParams &g, const Vec3 &x);

struct AnnealReport {
  PetscInt steps = 0, neighbour_builds = 0, projections = 0; ///< projections: over all ranks
  double kinetic = 0.0;    ///< final kinetic energy per particle [m_u um^2/us^2]
  double max_offset = 0.0; ///< largest distance off the ideal surface [um]
};

/// Places the particles (deterministically from the seed: the same vesicle on any number of
/// ranks) and anneals them. sigma [um] is the kernel cutoff of the annealing pressure. With
/// g.cache set, an annealed vesicle is read from the cache when a valid file is there (bitwise
/// the particles of the anneal, report included) and stored after an anneal otherwise
/// (geometry_cache.hpp). ps holds the owned particles only: no ghost layer either way.
PetscErrorCode BuildVesicle(MPI_Comm comm, const GeometryParams &g, double sigma, ParticleSet &ps,
                            AnnealReport *report);

} // namespace spamguv

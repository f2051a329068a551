// The particles' triangulation: the surface through the particles as a triangle mesh, from a
// well-kept library (Qhull). A closed star-shaped vesicle is triangulated as the convex hull of its
// particles projected radially onto the unit sphere about their centroid, which is their spherical
// Delaunay triangulation; the flat periodic patch as the planar Delaunay triangulation of the
// particles and their periodic images. Each rank triangulates its owned and ghost particles and
// keeps the triangles that touch an owned particle (docs/theory.md, "The cotangent Laplacian").
#pragma once

#include "spamguv/particles/particles.hpp"

#include <array>
#include <string>

namespace spamguv {

/// Triangles (local particle indices: owned or ghost) around the owned particles of one rank.
struct LocalTriangulation {
  std::vector<std::array<PetscInt, 3>> triangles;
  /// For owned particle i, the triangles incident to it: star[star_offset[i] .. star_offset[i+1]).
  std::vector<PetscInt> star_offset, star;
  double max_circumradius = 0.0; ///< largest circumradius of a kept triangle [um]
};

/// Triangulates the owned and ghost particles (collective: the centroid). Fails with a message
/// when the star of an owned particle is not a closed fan of triangles, or when the ghost layer is
/// too thin for the triangles it holds (their circumcircles must lie inside it).
PetscErrorCode TriangulateParticles(const ParticleSet &ps, LocalTriangulation *t);

/// The surface's triangles for a picture of it (the XDMF topology of the output series): each
/// triangle once over all ranks, on the rank that owns its lowest-index particle, as global
/// particle indices (3 per triangle), lowest first, turned outwards (+z on the patch), sorted, so
/// that the ranks' lists in rank order are the same on any number of ranks. On the patch the
/// triangles across a periodic edge are left out: drawn with the wrapped positions they would span
/// the box. Collective. Where no triangulation can be made, triangles is empty and *why says why
/// (the same on every rank), instead of an error.
PetscErrorCode SurfaceTriangles(const ParticleSet &ps, std::vector<PetscInt> *triangles,
                                std::string *why);

} // namespace spamguv

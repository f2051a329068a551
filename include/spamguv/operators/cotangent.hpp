// The cotangent Laplacian on the particles' triangulation (docs/theory.md, "The cotangent
// Laplacian"): the P1 finite-element stiffness of the triangulated surface, K_ij = (cot a_ij +
// cot b_ij) / 2 and K_ii = -sum_j K_ij, with lumped areas W_i = sum_j K_ij |x_i - x_j|^2 / 4,
// the particle's circumcentric dual (Voronoi) cell. L = W^-1 K is W-self-adjoint (W L = K
// symmetric), negative semi-definite, conserves sum_i W_i phi_i (1^T K = 0), and its spectrum
// converges at second order in the particle spacing.
#pragma once

#include "spamguv/geometry/triangulation.hpp"

#include <petscmat.h>

namespace spamguv {

/// Assembles L = W^-1 K (N x N, MATAIJ, caller destroys it) and fills area (a field of ps) with
/// the lumped areas W_i [um^2]. Collective. K is exactly symmetric: each entry is the mean of the
/// values its two rows' ranks computed, and the diagonal closes each row to a zero sum.
PetscErrorCode AssembleCotangentLaplacian(const ParticleSet &ps, Mat *lap, Vec area);

} // namespace spamguv

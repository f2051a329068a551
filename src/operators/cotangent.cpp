#include "spamguv/operators/cotangent.hpp"

#include <algorithm>
#include <map>

namespace spamguv {

// Row i of K (off-diagonal entries, by global column) and the lumped area of owned particle i:
// each triangle of its star adds half the cotangent of the angle opposite each edge at i.
static void CotangentRow(const ParticleSet &ps, const LocalTriangulation &t, PetscInt i,
                         std::map<PetscInt, double> &row, double *area) {
  const Vec3 &pi = ps.pos()[i];
  std::vector<double> areas;
  row.clear();
  for (PetscInt s = t.star_offset[i]; s < t.star_offset[i + 1]; ++s) {
    const auto &tri = t.triangles[t.star[s]];
    PetscInt j = -1, k = -1;
    for (PetscInt v : tri)
      if (v != i) (j < 0 ? j : k) = v;
    const Vec3 xj = ps.Separation(pi, ps.pos()[j]), xk = ps.Separation(pi, ps.pos()[k]);
    const Vec3 jk = xk - xj;
    const double twice_area = xj.cross(xk).norm();
    const double cot_k = (-xk).dot(-jk) / twice_area, cot_j = (-xj).dot(jk) / twice_area;
    row[ps.gid(j)] += 0.5 * cot_k; // the angle at k is opposite edge ij
    row[ps.gid(k)] += 0.5 * cot_j; // the angle at j is opposite edge ik
    // the triangle's part of the circumcentric dual cell of i (the Voronoi cell on a Delaunay
    // triangulation): the same whichever diagonal splits four cocircular particles
    areas.push_back(0.125 * (cot_k * xj.squaredNorm() + cot_j * xk.squaredNorm()));
  }
  std::sort(areas.begin(), areas.end()); // the same sum on any number of ranks
  *area = 0.0;
  for (double a : areas)
    *area += a;
}

PetscErrorCode AssembleCotangentLaplacian(const ParticleSet &ps, Mat *lap, Vec area) {
  LocalTriangulation t;
  Mat k, kt;
  std::map<PetscInt, double> row;
  PetscFunctionBeginUser;
  PetscCall(TriangulateParticles(ps, &t));
  PetscCall(PetscLogEventBegin(kEvents.assemble, 0, 0, 0, 0));
  const PetscInt owned = ps.owned(), rstart = ps.begin(), rend = ps.end();
  // the rows in CSR form (diagonal first, as 0: it is set once K is symmetric)
  std::vector<PetscInt> offset(1, 0), cols, dnz(owned), onz(owned, 0);
  std::vector<double> vals, w(owned);
  for (PetscInt i = 0; i < owned; ++i) {
    CotangentRow(ps, t, i, row, &w[i]);
    cols.push_back(ps.gid(i));
    vals.push_back(0.0);
    dnz[i] = 1;
    for (const auto &e : row) {
      cols.push_back(e.first);
      vals.push_back(e.second);
      (e.first >= rstart && e.first < rend ? dnz[i] : onz[i]) += 1;
    }
    offset.push_back((PetscInt)cols.size());
  }
  PetscCall(MatCreateAIJ(ps.comm(), owned, owned, ps.size(), ps.size(), 0, dnz.data(), 0,
                         onz.data(), &k));
  for (PetscInt i = 0; i < owned; ++i) {
    const PetscInt r = rstart + i;
    PetscCall(MatSetValues(k, 1, &r, offset[i + 1] - offset[i], &cols[offset[i]], &vals[offset[i]],
                           INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(k, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(k, MAT_FINAL_ASSEMBLY));
  // exact symmetry whatever each rank's triangulation chose where four particles are cocircular
  PetscCall(MatTranspose(k, MAT_INITIAL_MATRIX, &kt));
  PetscCall(MatAXPY(k, 1.0, kt, UNKNOWN_NONZERO_PATTERN));
  PetscCall(MatDestroy(&kt));
  PetscCall(MatScale(k, 0.5));
  // diagonal: minus the row's off-diagonal sum, in column order
  std::vector<double> diag(owned);
  for (PetscInt i = 0; i < owned; ++i) {
    PetscInt nc;
    const PetscInt *c;
    const PetscScalar *v;
    double s = 0.0;
    PetscCall(MatGetRow(k, rstart + i, &nc, &c, &v));
    for (PetscInt q = 0; q < nc; ++q)
      if (c[q] != rstart + i) s += PetscRealPart(v[q]);
    PetscCall(MatRestoreRow(k, rstart + i, &nc, &c, &v));
    diag[i] = -s;
  }
  for (PetscInt i = 0; i < owned; ++i)
    PetscCall(MatSetValue(k, rstart + i, rstart + i, diag[i], INSERT_VALUES));
  PetscCall(MatAssemblyBegin(k, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(k, MAT_FINAL_ASSEMBLY));
  double wmin = *std::min_element(w.begin(), w.end()), wmin_all;
  PetscCallMPI(MPIU_Allreduce(&wmin, &wmin_all, 1, MPI_DOUBLE, MPI_MIN, ps.comm()));
  PetscCheck(wmin_all > 0, ps.comm(), PETSC_ERR_USER_INPUT,
             "The cotangent Laplacian's dual area of a particle is %g um^2, not positive: the "
             "particles' triangulation has obtuse angles that do not form a Delaunay mesh "
             "(anneal the vesicle, -geom_surface smooth)",
             wmin_all);
  PetscScalar *a;
  PetscCall(VecGetArray(area, &a));
  for (PetscInt i = 0; i < owned; ++i)
    a[i] = w[i];
  PetscCall(VecRestoreArray(area, &a));
  Vec winv;
  PetscCall(VecDuplicate(area, &winv));
  PetscCall(VecCopy(area, winv));
  PetscCall(VecReciprocal(winv));
  PetscCall(MatDiagonalScale(k, winv, nullptr)); // L = W^-1 K
  PetscCall(VecDestroy(&winv));
  PetscCall(PetscLogEventEnd(kEvents.assemble, 0, 0, 0, 0));
  *lap = k;
  PetscFunctionReturn(0);
}

} // namespace spamguv

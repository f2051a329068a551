#include "spamguv/triangulation.hpp"

#include <libqhull_r/qhull_ra.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace spamguv {

// Facets of Qhull's triangulated output ('Qt') as triples of input point ids. For a Delaunay
// triangulation ('d') the upper-hull facets are not triangles of it and are left out.
static PetscErrorCode QhullTriangles(int dim, std::vector<double> &coords, const char flags[],
                                     std::vector<std::array<int, 3>> *out) {
  qhT qh_qh;
  qhT *qh = &qh_qh;
  FILE *err = std::tmpfile();
  const int npoints = (int)(coords.size() / dim);
  PetscFunctionBeginUser;
  qh_zero(qh, err);
  std::string command = std::string("qhull ") + flags;
  const int code =
      qh_new_qhull(qh, dim, npoints, coords.data(), False, (char *)command.c_str(), nullptr, err);
  std::string message;
  if (code) {
    char buf[512] = "";
    std::rewind(err);
    const size_t len = std::fread(buf, 1, sizeof(buf) - 1, err);
    buf[len] = '\0';
    message = buf;
  } else {
    facetT *facet;
    vertexT *vertex, **vertexp;
    FORALLfacets {
      if (facet->upperdelaunay) continue;
      std::array<int, 3> tri{};
      int k = 0;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) tri[k] = qh_pointid(qh, vertex->point);
        ++k;
      }
      if (k == 3) out->push_back(tri);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (err) std::fclose(err);
  PetscCheck(!code, PETSC_COMM_SELF, PETSC_ERR_LIB,
             "Qhull could not triangulate %d particles (code %d): %s", npoints, code,
             message.c_str());
  PetscFunctionReturn(0);
}

// Closed vesicle: hull of the particles projected onto the unit sphere about the centroid.
static PetscErrorCode ClosedSurfacePoints(const ParticleSet &ps, std::vector<double> &coords,
                                          std::vector<PetscInt> &local) {
  Vec3 c;
  PetscFunctionBeginUser;
  PetscCall(ps.Centroid(&c));
  coords.resize(3 * ps.local());
  local.resize(ps.local());
  for (PetscInt k = 0; k < ps.local(); ++k) {
    const Vec3 u = (ps.pos()[k] - c).normalized();
    for (int d = 0; d < 3; ++d)
      coords[3 * k + d] = u[d];
    local[k] = k;
  }
  PetscFunctionReturn(0);
}

// Periodic patch: every particle wrapped into the box, then its images within the ghost halo of
// the box's edges, so that every owned particle's Delaunay star lies among the points.
static void PeriodicPoints(const ParticleSet &ps, std::vector<double> &coords,
                           std::vector<PetscInt> &local) {
  const double lx = ps.periodicity().lx, ly = ps.periodicity().ly;
  const double m =
      std::max(ps.halo(), 4.0 * std::sqrt(lx * ly / ps.size())); // at least a few spacings
  coords.clear();
  local.clear();
  std::vector<std::array<double, 2>> wrapped(ps.local());
  for (PetscInt k = 0; k < ps.local(); ++k) {
    const Vec3 &p = ps.pos()[k];
    wrapped[k] = {p.x() - lx * std::floor(p.x() / lx), p.y() - ly * std::floor(p.y() / ly)};
    coords.insert(coords.end(), wrapped[k].begin(), wrapped[k].end());
    local.push_back(k);
  }
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b) {
      if (!a && !b) continue;
      for (PetscInt k = 0; k < ps.local(); ++k) {
        const double x = wrapped[k][0] + a * lx, y = wrapped[k][1] + b * ly;
        if (x < -m || x > lx + m || y < -m || y > ly + m) continue;
        coords.push_back(x);
        coords.push_back(y);
        local.push_back(k);
      }
    }
}

PetscErrorCode TriangulateParticles(const ParticleSet &ps, LocalTriangulation *t) {
  std::vector<double> coords;
  std::vector<PetscInt> local; // input point id -> local particle index
  std::vector<std::array<int, 3>> facets;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.triangulate, 0, 0, 0, 0));
  const bool periodic = ps.periodicity().on;
  if (periodic)
    PeriodicPoints(ps, coords, local);
  else
    PetscCall(ClosedSurfacePoints(ps, coords, local));
  PetscCall(QhullTriangles(periodic ? 2 : 3, coords, periodic ? "d Qt Qbb" : "Qt", &facets));
  // keep the facets with an owned particle as such (for the patch: not as a periodic image)
  const PetscInt owned = ps.owned();
  std::vector<std::vector<PetscInt>> star(owned);
  t->triangles.clear();
  t->max_circumradius = 0.0;
  for (const auto &f : facets) {
    if (f[0] >= owned && f[1] >= owned && f[2] >= owned) continue;
    const PetscInt id = (PetscInt)t->triangles.size();
    t->triangles.push_back({local[f[0]], local[f[1]], local[f[2]]});
    for (int v : f)
      if (v < owned) star[v].push_back(id);
    const Vec3 &p0 = ps.pos()[local[f[0]]];
    const Vec3 a = ps.Separation(p0, ps.pos()[local[f[1]]]),
               b = ps.Separation(p0, ps.pos()[local[f[2]]]);
    const double area2 = a.cross(b).norm();
    const double r = a.norm() * b.norm() * (a - b).norm() / (2.0 * area2);
    t->max_circumradius = std::max(t->max_circumradius, std::isfinite(r) ? r : INFINITY);
  }
  t->star_offset.assign(1, 0);
  t->star.clear();
  PetscInt open = -1;
  for (PetscInt i = 0; i < owned; ++i) {
    std::map<PetscInt, int> seen; // a closed fan meets every neighbour in exactly two triangles
    for (PetscInt id : star[i])
      for (PetscInt v : t->triangles[id])
        if (v != i) ++seen[v];
    bool closed = star[i].size() >= 3;
    for (const auto &s : seen)
      closed &= s.second == 2;
    if (!closed && open < 0) open = ps.gid(i);
    t->star.insert(t->star.end(), star[i].begin(), star[i].end());
    t->star_offset.push_back((PetscInt)t->star.size());
  }
  PetscInt bad = open, worst;
  PetscCallMPI(MPIU_Allreduce(&bad, &worst, 1, MPIU_INT, MPI_MAX, ps.comm()));
  PetscCheck(worst < 0, ps.comm(), PETSC_ERR_USER_INPUT,
             "The particles' triangulation is not a closed surface around particle %" PetscInt_FMT
             " (the cotangent Laplacian needs a star-shaped vesicle or the flat patch, with "
             "distinct particles)",
             worst);
  double rmax;
  PetscCallMPI(MPIU_Allreduce(&t->max_circumradius, &rmax, 1, MPI_DOUBLE, MPI_MAX, ps.comm()));
  t->max_circumradius = rmax;
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(ps.comm(), &size));
  // a triangle is Delaunay in the whole set when its circumcircle, within 2 r of an owned particle,
  // holds no other particle: on one rank every particle is present
  PetscCheck(size == 1 || 2.0 * rmax < ps.halo(), ps.comm(), PETSC_ERR_PLIB,
             "A triangle's circumcircle (radius %g um) reaches beyond the ghost layer (%g um)",
             rmax, ps.halo());
  PetscCall(PetscLogEventEnd(kEvents.triangulate, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

} // namespace spamguv

#include "spamguv/geometry/triangulation.hpp"

#include <libqhull_r/qhull_ra.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace spamguv {

// Facets of Qhull's triangulated output ('Qt') as triples of input point ids. For a Delaunay
// triangulation ('d') the upper-hull facets are not triangles of it and are left out. Returns
// Qhull's message when it fails, "" otherwise: the caller makes the failure collective, so that a
// rank whose points Qhull rejects does not leave the others waiting.
static std::string QhullTriangles(int dim, std::vector<double> &coords, const char flags[],
                                  std::vector<std::array<int, 3>> *out) {
  qhT qh_qh;
  qhT *qh = &qh_qh;
  FILE *err = std::tmpfile();
  const int npoints = (int)(coords.size() / dim);
  qh_zero(qh, err);
  std::string command = std::string("qhull ") + flags;
  const int code =
      qh_new_qhull(qh, dim, npoints, coords.data(), False, (char *)command.c_str(), nullptr, err);
  std::string message;
  if (code) {
    char buf[512] = "";
    if (err) {
      std::rewind(err);
      const size_t len = std::fread(buf, 1, sizeof(buf) - 1, err);
      buf[len] = '\0';
    }
    message = "Qhull could not triangulate " + std::to_string(npoints) + " particles (code " +
              std::to_string(code) + "): " + buf;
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
  return message;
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

// The triangulation, or in *why the reason there is none (the same on every rank) with the error
// code TriangulateParticles raises for it. Collective.
static PetscErrorCode Triangulate(const ParticleSet &ps, LocalTriangulation *t, std::string *why,
                                  PetscErrorCode *code) {
  std::vector<double> coords;
  std::vector<PetscInt> local; // input point id -> local particle index
  std::vector<std::array<int, 3>> facets;
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  why->clear();
  *code = 0;
  PetscCallMPI(MPI_Comm_rank(ps.comm(), &rank));
  PetscCallMPI(MPI_Comm_size(ps.comm(), &size));
  const bool periodic = ps.periodicity().on;
  if (periodic)
    PeriodicPoints(ps, coords, local);
  else
    PetscCall(ClosedSurfacePoints(ps, coords, local));
  const std::string qhull =
      QhullTriangles(periodic ? 2 : 3, coords, periodic ? "d Qt Qbb" : "Qt", &facets);
  PetscMPIInt first = qhull.empty() ? size : rank, failed;
  PetscCallMPI(MPIU_Allreduce(&first, &failed, 1, MPI_INT, MPI_MIN, ps.comm()));
  if (failed < size) { // the first failing rank's message on every rank
    char buf[768] = "";
    if (rank == failed) PetscCall(PetscStrncpy(buf, qhull.c_str(), sizeof(buf)));
    PetscCallMPI(MPI_Bcast(buf, sizeof(buf), MPI_CHAR, failed, ps.comm()));
    *why = buf;
    *code = PETSC_ERR_LIB;
    PetscFunctionReturn(0);
  }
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
  if (worst >= 0) {
    *why = "The particles' triangulation is not a closed surface around particle " +
           std::to_string(worst) +
           " (the cotangent Laplacian needs a star-shaped vesicle or the flat patch, with "
           "distinct particles)";
    *code = PETSC_ERR_USER_INPUT;
    PetscFunctionReturn(0);
  }
  double rmax;
  PetscCallMPI(MPIU_Allreduce(&t->max_circumradius, &rmax, 1, MPI_DOUBLE, MPI_MAX, ps.comm()));
  t->max_circumradius = rmax;
  // a triangle is Delaunay in the whole set when its circumcircle, within 2 r of an owned particle,
  // holds no other particle: on one rank every particle is present
  if (size > 1 && !(2.0 * rmax < ps.halo())) {
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "A triangle's circumcircle (radius %g um) reaches beyond the ghost layer (%g um)",
                  rmax, ps.halo());
    *why = buf;
    *code = PETSC_ERR_PLIB;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TriangulateParticles(const ParticleSet &ps, LocalTriangulation *t) {
  std::string why;
  PetscErrorCode code;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.triangulate, 0, 0, 0, 0));
  PetscCall(Triangulate(ps, t, &why, &code));
  PetscCheck(why.empty(), ps.comm(), code, "%s", why.c_str());
  PetscCall(PetscLogEventEnd(kEvents.triangulate, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode SurfaceTriangles(const ParticleSet &ps, std::vector<PetscInt> *triangles,
                                std::string *why) {
  LocalTriangulation t;
  PetscErrorCode code;
  Vec3 c(0, 0, 0);
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.triangulate, 0, 0, 0, 0));
  triangles->clear();
  PetscCall(Triangulate(ps, &t, why, &code));
  const Periodicity &per = ps.periodicity();
  if (why->empty() && !per.on) PetscCall(ps.Centroid(&c));
  std::vector<std::array<PetscInt, 3>> mine;
  if (!why->empty()) t.triangles.clear();
  for (const auto &f : t.triangles) {
    const Vec3 &a = ps.pos()[f[0]], &b = ps.pos()[f[1]], &d = ps.pos()[f[2]];
    // a triangle across a periodic edge joins particles on opposite sides of the box: drawn with
    // the stored (wrapped) positions it would span the whole patch, so it is left out
    if (per.on) {
      bool wraps = false;
      for (const Vec3 &e : {Vec3(b - a), Vec3(d - b), Vec3(a - d)})
        wraps |= std::abs(e.x()) > 0.5 * per.lx || std::abs(e.y()) > 0.5 * per.ly;
      if (wraps) continue;
    }
    std::array<PetscInt, 3> g = {ps.gid(f[0]), ps.gid(f[1]), ps.gid(f[2])};
    const PetscInt lo = *std::min_element(g.begin(), g.end());
    if (lo < ps.begin() || lo >= ps.end()) continue; // the rank of its lowest particle writes it
    // turned outwards (+z on the patch), judged on the projected directions Qhull triangulated,
    // which stay a convex hull however the membrane is dented
    double out;
    if (per.on)
      out = (b - a).cross(d - a).z();
    else {
      const Vec3 ua = (a - c).normalized(), ub = (b - c).normalized(), ud = (d - c).normalized();
      out = (ub - ua).cross(ud - ua).dot(ua);
    }
    if (out < 0) std::swap(g[1], g[2]);
    // lowest index first, then sorted: the same list on any number of ranks
    std::rotate(g.begin(), std::min_element(g.begin(), g.end()), g.end());
    mine.push_back(g);
  }
  std::sort(mine.begin(), mine.end());
  for (const auto &g : mine)
    triangles->insert(triangles->end(), g.begin(), g.end());
  PetscCall(PetscLogEventEnd(kEvents.triangulate, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

} // namespace spamguv

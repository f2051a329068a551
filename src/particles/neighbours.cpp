#include "spamguv/particles/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace spamguv {

namespace {

struct CellGrid {
  double lo[3], h[3];
  std::int64_t n[3];
  bool wrap[2];
  std::int64_t Coord(int d, double x) const {
    std::int64_t c = (std::int64_t)std::floor((x - lo[d]) / h[d]);
    if (d < 2 && wrap[d]) c = ((c % n[d]) + n[d]) % n[d];
    return std::clamp<std::int64_t>(c, 0, n[d] - 1);
  }
  std::int64_t Key(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return x + n[0] * (y + n[1] * z);
  }
};

} // namespace

PetscErrorCode NeighbourList::Build(ParticleSet &ps, double cutoff, double skin) {
  PetscFunctionBeginUser;
  cutoff_ = cutoff;
  skin_ = skin;
  const double reach = cutoff + skin;
  if (ps.halo() < reach) PetscCall(ps.BuildGhostLayer(reach));
  PetscCall(PetscLogEventBegin(kEvents.neighbours, 0, 0, 0, 0));
  const auto &pos = ps.pos();
  const PetscInt nl = ps.local(), no = ps.owned();
  const Periodicity &per = ps.periodicity();

  CellGrid g{};
  double hi[3];
  for (int d = 0; d < 3; ++d) {
    g.lo[d] = std::numeric_limits<double>::infinity();
    hi[d] = -g.lo[d];
  }
  for (PetscInt k = 0; k < nl; ++k)
    for (int d = 0; d < 3; ++d) {
      g.lo[d] = std::min(g.lo[d], pos[k][d]);
      hi[d] = std::max(hi[d], pos[k][d]);
    }
  for (int d = 0; d < 3; ++d) {
    const double len = d == 0 ? per.lx : per.ly;
    if (d < 2 && per.on) {
      g.wrap[d] = true;
      g.lo[d] = 0.0;
      g.n[d] = std::max<std::int64_t>(1, (std::int64_t)std::floor(len / reach));
      g.h[d] = len / g.n[d];
      if (g.n[d] < 3) { // too few cells to wrap safely: one cell holds everything
        g.n[d] = 1;
        g.wrap[d] = false;
        g.h[d] = std::numeric_limits<double>::max();
      }
    } else {
      if (d < 2) g.wrap[d] = false;
      const double span = nl ? hi[d] - g.lo[d] : 0.0;
      g.n[d] = std::max<std::int64_t>(1, (std::int64_t)std::floor(span / reach) + 1);
      g.h[d] = reach;
    }
  }
  std::vector<std::pair<std::int64_t, PetscInt>> keyed(nl);
  std::vector<std::int64_t> cx(nl), cy(nl), cz(nl);
  for (PetscInt k = 0; k < nl; ++k) {
    cx[k] = g.Coord(0, pos[k].x());
    cy[k] = g.Coord(1, pos[k].y());
    cz[k] = g.Coord(2, pos[k].z());
    keyed[k] = {g.Key(cx[k], cy[k], cz[k]), k};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::int64_t> cell_key;
  std::vector<PetscInt> cell_start;
  for (PetscInt k = 0; k < nl; ++k)
    if (k == 0 || keyed[k].first != keyed[k - 1].first) {
      cell_key.push_back(keyed[k].first);
      cell_start.push_back(k);
    }
  cell_start.push_back(nl);

  // cell by cell: the candidates of the 27 surrounding cells are gathered once and filtered for
  // each owned particle of the cell
  std::vector<std::vector<PetscInt>> rows(no);
  std::vector<std::pair<PetscInt, PetscInt>> cand, row; // (gid, local index)
  const double r2max = reach * reach;
  for (size_t c = 0; c + 1 < cell_start.size(); ++c) {
    bool has_owned = false;
    for (PetscInt s = cell_start[c]; s < cell_start[c + 1]; ++s)
      has_owned |= keyed[s].second < no;
    if (!has_owned) continue;
    const PetscInt k0 = keyed[cell_start[c]].second;
    cand.clear();
    auto take = [&](size_t cc) {
      for (PetscInt s = cell_start[cc]; s < cell_start[cc + 1]; ++s)
        cand.emplace_back(ps.gid(keyed[s].second), keyed[s].second);
    };
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        std::int64_t qy = cy[k0] + dy, qz = cz[k0] + dz;
        if (g.wrap[1])
          qy = ((qy % g.n[1]) + g.n[1]) % g.n[1];
        else if (qy < 0 || qy >= g.n[1])
          continue;
        if (qz < 0 || qz >= g.n[2]) continue;
        const std::int64_t x0 = cx[k0] - 1, x1 = cx[k0] + 1;
        if (!g.wrap[0] ||
            (x0 >= 0 && x1 < g.n[0])) { // the three cells of the row are consecutive keys
          const std::int64_t klo = g.Key(std::max<std::int64_t>(x0, 0), qy, qz),
                             khi = g.Key(std::min<std::int64_t>(x1, g.n[0] - 1), qy, qz);
          for (auto it = std::lower_bound(cell_key.begin(), cell_key.end(), klo);
               it != cell_key.end() && *it <= khi; ++it)
            take(it - cell_key.begin());
          continue;
        }
        for (int dx = -1; dx <= 1; ++dx) {
          const std::int64_t qx = ((cx[k0] + dx) % g.n[0] + g.n[0]) % g.n[0];
          const auto it = std::lower_bound(cell_key.begin(), cell_key.end(), g.Key(qx, qy, qz));
          if (it != cell_key.end() && *it == g.Key(qx, qy, qz)) take(it - cell_key.begin());
        }
      }
    for (PetscInt s = cell_start[c]; s < cell_start[c + 1]; ++s) {
      const PetscInt i = keyed[s].second;
      if (i >= no) continue;
      row.clear();
      for (const auto &e : cand)
        if (e.second != i && ps.Separation(pos[i], pos[e.second]).squaredNorm() < r2max)
          row.push_back(e);
      std::sort(row.begin(), row.end()); // by global index: the same order on any rank count
      rows[i].resize(row.size());
      for (size_t k = 0; k < row.size(); ++k)
        rows[i][k] = row[k].second;
    }
  }
  offset_.assign(no + 1, 0);
  for (PetscInt i = 0; i < no; ++i)
    offset_[i + 1] = offset_[i] + (PetscInt)rows[i].size();
  index_.resize(offset_[no]);
  for (PetscInt i = 0; i < no; ++i)
    std::copy(rows[i].begin(), rows[i].end(), index_.begin() + offset_[i]);
  reference_.assign(pos.begin(), pos.begin() + no);
  epoch_ = ps.epoch();
  ++builds_;
  PetscCall(PetscLogEventEnd(kEvents.neighbours, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode NeighbourList::NeedsRebuild(const ParticleSet &ps, bool *rebuild) const {
  double dmax = 0.0, g;
  PetscFunctionBeginUser;
  if ((PetscInt)reference_.size() != ps.owned())
    dmax = std::numeric_limits<double>::max();
  else
    for (PetscInt i = 0; i < ps.owned(); ++i)
      dmax = std::max(dmax, ps.Separation(reference_[i], ps.pos()[i]).squaredNorm());
  PetscCallMPI(MPIU_Allreduce(&dmax, &g, 1, MPI_DOUBLE, MPI_MAX, ps.comm()));
  *rebuild = std::sqrt(g) > 0.5 * skin_;
  PetscFunctionReturn(0);
}

PetscErrorCode NeighbourList::Update(ParticleSet &ps, bool *rebuilt) {
  bool need;
  PetscFunctionBeginUser;
  PetscCall(NeedsRebuild(ps, &need));
  if (need) {
    PetscCall(ps.BuildGhostLayer(std::max(ps.halo(), reach())));
    PetscCall(Build(ps, cutoff_, skin_));
  } else
    PetscCall(ps.RefreshGhosts());
  if (rebuilt) *rebuilt = need;
  PetscFunctionReturn(0);
}

} // namespace spamguv

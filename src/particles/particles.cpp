#include "spamguv/particles/particles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace spamguv {

ParticleSet::~ParticleSet() {
  DestroyScatters();
  VecDestroy(&template1_);
  VecDestroy(&template3_);
}

PetscErrorCode ParticleSet::DestroyScatters() {
  PetscFunctionBeginUser;
  PetscCall(VecScatterDestroy(&scatter1_));
  PetscCall(VecScatterDestroy(&scatter3_));
  PetscCall(VecDestroy(&ghost1_));
  PetscCall(VecDestroy(&ghost3_));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::Create(MPI_Comm comm, PetscInt n_global, double mass,
                                   Periodicity periodic) {
  PetscFunctionBeginUser;
  comm_ = comm;
  n_global_ = n_global;
  mass_ = mass;
  periodic_ = periodic;
  PetscCall(VecDestroy(&template1_));
  PetscCall(VecDestroy(&template3_));
  PetscCall(VecCreateMPI(comm, PETSC_DECIDE, n_global, &template1_));
  PetscCall(VecGetOwnershipRange(template1_, &rstart_, &rend_));
  PetscCall(VecCreate(comm, &template3_));
  PetscCall(VecSetSizes(template3_, 3 * owned(), 3 * n_global));
  PetscCall(VecSetBlockSize(template3_, 3));
  PetscCall(VecSetType(template3_, VECMPI));
  pos_.assign(owned(), Vec3::Zero());
  site_.clear();
  ghost_gid_.clear();
  halo_ = -1.0;
  ++epoch_;
  PetscFunctionReturn(0);
}

Vec3 ParticleSet::Separation(const Vec3 &ri, const Vec3 &rj) const {
  Vec3 d = rj - ri;
  if (periodic_.on) {
    d.x() -= periodic_.lx * std::round(d.x() / periodic_.lx);
    d.y() -= periodic_.ly * std::round(d.y() / periodic_.ly);
  }
  return d;
}

void ParticleSet::WrapOwned() {
  if (!periodic_.on) return;
  for (PetscInt i = 0; i < owned(); ++i) {
    pos_[i].x() -= periodic_.lx * std::floor(pos_[i].x() / periodic_.lx);
    pos_[i].y() -= periodic_.ly * std::floor(pos_[i].y() / periodic_.ly);
  }
}

// Distance along one axis from coordinate x to the interval [lo, hi], periodic with length len
// when len > 0.
static double AxisGap(double x, double lo, double hi, double len) {
  auto gap = [&](double y) { return std::max({0.0, lo - y, y - hi}); };
  if (len <= 0.0) return gap(x);
  return std::min({gap(x), gap(x - len), gap(x + len)});
}

PetscErrorCode ParticleSet::BuildGhostLayer(double halo) {
  PetscMPIInt size, rank;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(kEvents.ghosts, 0, 0, 0, 0));
  PetscCallMPI(MPI_Comm_size(comm_, &size));
  PetscCallMPI(MPI_Comm_rank(comm_, &rank));
  PetscCall(DestroyScatters());
  pos_.resize(owned());
  double box[6];
  for (int d = 0; d < 3; ++d) {
    box[d] = std::numeric_limits<double>::infinity();
    box[3 + d] = -std::numeric_limits<double>::infinity();
  }
  for (PetscInt i = 0; i < owned(); ++i)
    for (int d = 0; d < 3; ++d) {
      box[d] = std::min(box[d], pos_[i][d]);
      box[3 + d] = std::max(box[3 + d], pos_[i][d]);
    }
  std::vector<double> boxes(6 * size);
  PetscCallMPI(MPI_Allgather(box, 6, MPI_DOUBLE, boxes.data(), 6, MPI_DOUBLE, comm_));
  const double len[3] = {periodic_.on ? periodic_.lx : 0.0, periodic_.on ? periodic_.ly : 0.0, 0.0};
  std::vector<std::vector<PetscInt>> send(size);
  for (PetscMPIInt q = 0; q < size; ++q) {
    if (q == rank || boxes[6 * q] > boxes[6 * q + 3]) continue;
    for (PetscInt i = 0; i < owned(); ++i) {
      double g2 = 0.0;
      for (int d = 0; d < 3; ++d) {
        const double g = AxisGap(pos_[i][d], boxes[6 * q + d], boxes[6 * q + 3 + d], len[d]);
        g2 += g * g;
      }
      if (g2 <= halo * halo) send[q].push_back(rstart_ + i);
    }
  }
  std::vector<PetscMPIInt> scount(size), rcount(size), sdisp(size + 1, 0), rdisp(size + 1, 0);
  for (PetscMPIInt q = 0; q < size; ++q)
    scount[q] = (PetscMPIInt)send[q].size();
  PetscCallMPI(MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm_));
  std::vector<PetscInt> sbuf;
  for (PetscMPIInt q = 0; q < size; ++q) {
    sdisp[q + 1] = sdisp[q] + scount[q];
    rdisp[q + 1] = rdisp[q] + rcount[q];
    sbuf.insert(sbuf.end(), send[q].begin(), send[q].end());
  }
  ghost_gid_.assign(rdisp[size], 0);
  PetscCallMPI(MPI_Alltoallv(sbuf.data(), scount.data(), sdisp.data(), MPIU_INT, ghost_gid_.data(),
                             rcount.data(), rdisp.data(), MPIU_INT, comm_));
  std::sort(ghost_gid_.begin(), ghost_gid_.end());

  IS is1, is3;
  const PetscInt ng = ghosts();
  PetscCall(ISCreateGeneral(PETSC_COMM_SELF, ng, ghost_gid_.data(), PETSC_COPY_VALUES, &is1));
  PetscCall(ISCreateBlock(PETSC_COMM_SELF, 3, ng, ghost_gid_.data(), PETSC_COPY_VALUES, &is3));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, ng, &ghost1_));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, 3 * ng, &ghost3_));
  PetscCall(VecSetBlockSize(ghost3_, 3));
  PetscCall(VecScatterCreate(template1_, is1, ghost1_, nullptr, &scatter1_));
  PetscCall(VecScatterCreate(template3_, is3, ghost3_, nullptr, &scatter3_));
  PetscCall(ISDestroy(&is1));
  PetscCall(ISDestroy(&is3));
  pos_.resize(local());
  halo_ = halo;
  ++epoch_;
  PetscCall(PetscLogEventEnd(kEvents.ghosts, 0, 0, 0, 0));
  PetscCall(RefreshGhosts());
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::DropGhostLayer() {
  PetscFunctionBeginUser;
  PetscCall(DestroyScatters());
  ghost_gid_.clear();
  pos_.resize(owned());
  halo_ = -1.0;
  ++epoch_;
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::RefreshGhosts() {
  PetscFunctionBeginUser;
  PetscCall(PositionsToVec(template3_));
  std::vector<Vec3> g;
  PetscCall(GatherVector(template3_, g));
  for (PetscInt k = owned(); k < local(); ++k)
    pos_[k] = g[k];
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::GatherScalar(Vec field, std::vector<double> &out) const {
  const PetscScalar *a;
  PetscFunctionBeginUser;
  out.resize(local());
  PetscCall(VecGetArrayRead(field, &a));
  std::copy(a, a + owned(), out.begin());
  PetscCall(VecRestoreArrayRead(field, &a));
  PetscCall(VecScatterBegin(scatter1_, field, ghost1_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(scatter1_, field, ghost1_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGetArrayRead(ghost1_, &a));
  std::copy(a, a + ghosts(), out.begin() + owned());
  PetscCall(VecRestoreArrayRead(ghost1_, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::GatherVector(Vec field, std::vector<Vec3> &out) const {
  const PetscScalar *a;
  PetscFunctionBeginUser;
  out.resize(local());
  PetscCall(VecGetArrayRead(field, &a));
  for (PetscInt i = 0; i < owned(); ++i)
    out[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  PetscCall(VecRestoreArrayRead(field, &a));
  PetscCall(VecScatterBegin(scatter3_, field, ghost3_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(scatter3_, field, ghost3_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGetArrayRead(ghost3_, &a));
  for (PetscInt k = 0; k < ghosts(); ++k)
    out[owned() + k] = Vec3(a[3 * k], a[3 * k + 1], a[3 * k + 2]);
  PetscCall(VecRestoreArrayRead(ghost3_, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::CreateField(const char name[], Vec *v) const {
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(template1_, v));
  PetscCall(PetscObjectSetName((PetscObject)*v, name));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::CreateVectorField(const char name[], Vec *v) const {
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(template3_, v));
  PetscCall(PetscObjectSetName((PetscObject)*v, name));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::PositionsToVec(Vec x) const {
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(x, &a));
  for (PetscInt i = 0; i < owned(); ++i)
    for (int d = 0; d < 3; ++d)
      a[3 * i + d] = pos_[i][d];
  PetscCall(VecRestoreArray(x, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::PositionsFromVec(Vec x) {
  const PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(x, &a));
  for (PetscInt i = 0; i < owned(); ++i)
    pos_[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  PetscCall(VecRestoreArrayRead(x, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode ParticleSet::Centroid(Vec3 *c) const {
  double s[3] = {0, 0, 0}, g[3];
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < owned(); ++i)
    for (int d = 0; d < 3; ++d)
      s[d] += pos_[i][d];
  PetscCallMPI(MPIU_Allreduce(s, g, 3, MPI_DOUBLE, MPI_SUM, comm_));
  *c = Vec3(g[0], g[1], g[2]) / (double)n_global_;
  PetscFunctionReturn(0);
}

} // namespace spamguv

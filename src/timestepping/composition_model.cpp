// The composition model without time stepping (composition_model.hpp): mu, R(phi), dR/dphi, the
// free energy, the weights and the physical range.
#include "spamguv/timestepping/composition_model.hpp"

#include "spamguv/core/checks.hpp"

#include <algorithm>
#include <cmath>

namespace spamguv {

static const std::vector<std::string> kDynamicsNames = {"ch", "lg"};
static const std::vector<std::string> kStatNames = {"feedback", "projection", "none"};

PetscErrorCode CompositionParams::SetFromOptions(MPI_Comm comm) {
  int d = (int)dynamics, s = (int)stat;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Composition dynamics", "spamguv");
  PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_dynamics",
                              "Dynamics: ch (Cahn-Hilliard, Eq 17) or lg (Landau-Ginzburg, Eq 14)",
                              kDynamicsNames, &d, nullptr));
  // each dynamics' own options are read only where they apply (all under -help)
  const bool help = PetscOptionsObject->printhelp, ch = (Dynamics)d == Dynamics::CahnHilliard;
  if (help || ch)
    PetscCall(PetscOptionsReal("-comp_mobility", "CH mobility M* (Table 1) [um^4/us]", nullptr,
                               mobility, &mobility, nullptr));
  if (help || !ch) {
    PetscCall(PetscOptionsReal("-comp_gamma", "LG coefficient Gamma* (Table 1) [um^2/us]", nullptr,
                               gamma, &gamma, nullptr));
    PetscCall(OptionsEnumByName(PetscOptionsObject, "-comp_stat",
                                "LG composition-stat: projection (exact), feedback (Eq 41) or none",
                                kStatNames, &s, nullptr));
  }
  if (help || (!ch && (CompositionStat)s == CompositionStat::Feedback))
    PetscCall(PetscOptionsReal(
        "-comp_stat_gain",
        "Integral gain K of the composition-stat, dalpha/dt = K (<phi> - <phi>_0) [1/us^2]",
        nullptr, stat_gain, &stat_gain, nullptr));
  PetscOptionsEnd();
  dynamics = (Dynamics)d;
  stat = (CompositionStat)s;
  PetscCall(noise.SetFromOptions(comm));
  PetscCall(solver.SetFromOptions(comm, dynamics == Dynamics::CahnHilliard));
  PetscCall(stepper.SetFromOptions(comm));
  PetscCall(fault.SetFromOptions(comm));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionParams::Check(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCall(CheckRange(comm, "-comp_mobility", mobility, 0.0, INFINITY, false, false, "um^4/us"));
  PetscCall(CheckRange(comm, "-comp_gamma", gamma, 0.0, INFINITY, false, false, "um^2/us"));
  PetscCall(CheckRange(comm, "-comp_stat_gain", stat_gain, 0.0, INFINITY, true, false, "1/us^2"));
  PetscCall(noise.Check(comm));
  PetscCall(solver.Check(comm));
  PetscCall(stepper.Check(comm));
  PetscCall(fault.Check(comm));
  PetscFunctionReturn(0);
}

CompositionModel::~CompositionModel() {
  MatDestroy(&dmu_);
  MatDestroy(&drhs_);
  MatDestroy(&lap_sell_);
  VecDestroy(&coupling_);
  VecDestroy(&rw_);
  VecDestroy(&d2v_);
  VecDestroy(&work_);
  VecDestroy(&work2_);
}

PetscErrorCode CompositionModel::Setup(const SpamSurface &surface, Mat lap, Vec h,
                                       const FreeEnergyParams &fe, const CompositionParams &params,
                                       double area) {
  PetscFunctionBeginUser;
  PetscCall(fe.Check(surface.particles().comm()));
  PetscCall(params.Check(surface.particles().comm()));
  PetscCheck(fe.coupling == Coupling::None || h, surface.particles().comm(),
             PETSC_ERR_ARG_WRONGSTATE, "Curvature coupling needs the curvature field");
  surface_ = &surface;
  fe_ = fe;
  params_ = params;
  lap_ = lap;
  h_ = h;
  n_ = surface.particles().size();
  weight_ = area / n_;
  PetscCall(UseWeights(surface.lumped_areas()));
  PetscCall(MatCreateVecs(lap, &work_, &work2_));
  PetscCall(RefreshProducts());
  PetscCall(VecDuplicate(work_, &coupling_));
  PetscCall(VecSet(coupling_, 0.0));
  PetscCall(FillCoupling()); // dC/dphi does not depend on phi: computed once per geometry
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::OperatorsChanged(Mat lap) {
  PetscFunctionBeginUser;
  PetscCall(FillCoupling()); // dC/dphi follows the new curvature
  PetscCall(UseWeights(surface_->lumped_areas()));
  if (lap != lap_) { // a new pattern: the matrices made from L are made again
    PetscCall(MatDestroy(&dmu_));
    PetscCall(MatDestroy(&drhs_));
    lap_ = lap;
  }
  PetscCall(RefreshProducts());
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::ProjectionColumn(Vec v) const {
  PetscFunctionBeginUser;
  PetscCheck(dmu_, PetscObjectComm((PetscObject)v), PETSC_ERR_ARG_WRONGSTATE,
             "The projection's column is taken after a Linearisation");
  if (rw_)
    PetscCall(VecCopy(rw_, work_));
  else
    PetscCall(VecSet(work_, 1.0));
  PetscCall(MatMultTranspose(dmu_, work_, v));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::FillCoupling() {
  const PetscScalar *hh;
  PetscScalar *c;
  PetscInt nl;
  PetscFunctionBeginUser;
  if (h_) {
    PetscCall(VecGetLocalSize(h_, &nl));
    PetscCall(VecGetArrayRead(h_, &hh));
    PetscCall(VecGetArray(coupling_, &c));
    for (PetscInt i = 0; i < nl; ++i)
      c[i] = fe_.dC(hh[i]);
    PetscCall(VecRestoreArray(coupling_, &c));
    PetscCall(VecRestoreArrayRead(h_, &hh));
    PetscCall(VecNorm(coupling_, NORM_INFINITY, &coupling_max_));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::LocalTerms(Vec phi, Vec out, bool second) const {
  const PetscScalar *p, *c;
  PetscScalar *o;
  PetscInt nl;
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(phi, &nl));
  PetscCall(VecGetArrayRead(phi, &p));
  PetscCall(VecGetArrayRead(coupling_, &c));
  PetscCall(VecGetArray(out, &o));
  for (PetscInt i = 0; i < nl; ++i)
    o[i] = second ? fe_.d2V(p[i]) : fe_.dV(p[i]) + c[i];
  PetscCall(VecRestoreArray(out, &o));
  PetscCall(VecRestoreArrayRead(coupling_, &c));
  PetscCall(VecRestoreArrayRead(phi, &p));
  PetscFunctionReturn(0);
}

// The SELL copy of L for products (sliced ELLPACK: rows in slices of 8, padded to the slice's
// longest, so that the product vectorises over rows; measured 1.1-1.8x faster than CSR at
// N = 1e6, docs/performance.md), made again whenever L changes.
PetscErrorCode CompositionModel::RefreshProducts() {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&lap_sell_));
  if (params_.solver.sell_products)
    PetscCall(MatConvert(lap_, MATSELL, MAT_INITIAL_MATRIX, &lap_sell_));
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::ChemicalPotential(Vec phi, Vec mu) const {
  PetscFunctionBeginUser;
  PetscCall(LocalTerms(phi, work2_, false));
  PetscCall(MatMult(products(), phi, mu));
  PetscCall(VecAYPX(mu, -fe_.kappa, work2_)); // mu = -kappa L phi + V*' + dC
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::RightHandSide(Vec phi, Vec r) const {
  PetscFunctionBeginUser;
  PetscCall(ChemicalPotential(phi, work_));
  if (params_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMult(products(), work_, r));
    PetscCall(VecScale(r, params_.mobility));
  } else {
    PetscCall(VecCopy(work_, r));
    PetscCall(VecScale(r, -params_.gamma));
    if (params_.stat == CompositionStat::Feedback) PetscCall(VecShift(r, -alpha_));
    if (params_.stat == CompositionStat::Projection) {
      PetscScalar s;
      PetscCall(WeightedSum(r, &s));
      PetscCall(VecShift(r, -s / total_weight_));
    }
  }
  PetscFunctionReturn(0);
}

// dR/dphi: CH M* L B, LG -Gamma* B, with B = diag(V*'') - kappa L (the projection's rank-one part
// is added by the callers).
PetscErrorCode CompositionModel::Linearisation(Vec phi, Mat *j) {
  PetscFunctionBeginUser;
  if (!dmu_)
    PetscCall(MatDuplicate(lap_, MAT_COPY_VALUES, &dmu_));
  else
    PetscCall(MatCopy(lap_, dmu_, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(dmu_, -fe_.kappa));
  if (!d2v_) PetscCall(VecDuplicate(work_, &d2v_));
  PetscCall(LocalTerms(phi, d2v_, true));
  PetscCall(MatDiagonalSet(dmu_, d2v_, ADD_VALUES));
  if (params_.dynamics == Dynamics::CahnHilliard) {
    PetscCall(MatMatMult(lap_, dmu_, drhs_ ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, PETSC_DEFAULT,
                         &drhs_));
    PetscCall(MatScale(drhs_, params_.mobility));
  } else {
    if (!drhs_)
      PetscCall(MatDuplicate(dmu_, MAT_COPY_VALUES, &drhs_));
    else
      PetscCall(MatCopy(dmu_, drhs_, SAME_NONZERO_PATTERN));
    PetscCall(MatScale(drhs_, -params_.gamma));
  }
  *j = drhs_;
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::TotalComposition(Vec phi, double *total) const {
  PetscScalar s;
  PetscFunctionBeginUser;
  PetscCall(WeightedSum(phi, &s));
  *total = PetscRealPart(s);
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::WeightedSum(Vec x, PetscScalar *s) const {
  PetscFunctionBeginUser;
  PetscCall(spamguv::WeightedSum(x, rw_, s));
  PetscFunctionReturn(0);
}

// Particle weights W_i = weight_ rw_i with rw_ of mean 1 (nullptr: uniform, rw_i = 1), so that the
// sums of the uniform case stay as they were.
PetscErrorCode CompositionModel::UseWeights(Vec areas) {
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&rw_));
  total_weight_ = (double)n_;
  if (areas) {
    PetscScalar sum;
    PetscCall(VecDuplicate(areas, &rw_));
    PetscCall(VecCopy(areas, rw_));
    PetscCall(VecSum(rw_, &sum));
    weight_ = PetscRealPart(sum) / n_;
    PetscCall(VecScale(rw_, 1.0 / weight_));
    PetscCall(VecSum(rw_, &sum));
    total_weight_ = PetscRealPart(sum);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CompositionModel::Energy(Vec phi, FreeEnergy *e) const {
  const PetscScalar *p, *lp, *hh = nullptr;
  PetscInt nl;
  double loc[4] = {0, 0, 0, 0}, glob[4];
  PetscFunctionBeginUser;
  PetscCall(MatMult(lap_, phi, work_));
  PetscCall(VecGetLocalSize(phi, &nl));
  PetscCall(VecGetArrayRead(phi, &p));
  PetscCall(VecGetArrayRead(work_, &lp));
  if (h_) PetscCall(VecGetArrayRead(h_, &hh));
  const PetscScalar *rw = nullptr;
  if (rw_) PetscCall(VecGetArrayRead(rw_, &rw));
  for (PetscInt i = 0; i < nl; ++i) {
    const double r = rw ? PetscRealPart(rw[i]) : 1.0;
    loc[0] += -0.5 * fe_.kappa * r * p[i] * lp[i];
    loc[1] += r * fe_.V(p[i]);
    loc[2] += hh ? r * fe_.C(p[i], hh[i]) : 0.0;
  }
  if (rw_) PetscCall(VecRestoreArrayRead(rw_, &rw));
  if (h_) PetscCall(VecRestoreArrayRead(h_, &hh));
  PetscCall(VecRestoreArrayRead(work_, &lp));
  PetscCall(VecRestoreArrayRead(phi, &p));
  PetscCallMPI(
      MPIU_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_SUM, PetscObjectComm((PetscObject)phi)));
  e->mixing = weight_ * glob[0];
  e->demixing = weight_ * glob[1];
  e->coupling = weight_ * glob[2];
  e->seed_eq46 =
      (2.0 * glob[0] / fe_.kappa + glob[1] + glob[2]); // sum_j (|grad phi_j|^2 + V*_j + C_j)
  PetscFunctionReturn(0);
}

// Beyond the outer roots of V*'(phi) = +-max_i |dC/dphi_i| the local force V*' + dC/dphi points
// back towards the wells at every particle: no state of the free energy lies further out. The
// range is that interval widened by range_margin of the wells' separation (V*' grows monotonically
// outside the wells of both potentials, so bisection finds the roots).
void CompositionModel::PhysicalRange(double *lo, double *hi) const {
  double w0, w1;
  fe_.Wells(&w0, &w1);
  const double width = w1 - w0, c = coupling_max_;
  auto outer = [&](double from, double dir) {
    double a = from, b = from + dir * width;
    for (int k = 0; dir * fe_.dV(b) < c; ++k) { // dV grows outward, unless V* is flat (a* = 0)
      if (k == 60) return dir * INFINITY;
      a = b;
      b = from + (b - from) * 2;
    }
    for (int k = 0; k < 100; ++k) {
      const double mid = 0.5 * (a + b);
      (dir * fe_.dV(mid) < c ? a : b) = mid;
    }
    return b;
  };
  *lo = outer(w0, -1.0) - params_.stepper.range_margin * width;
  *hi = outer(w1, 1.0) + params_.stepper.range_margin * width;
}

} // namespace spamguv

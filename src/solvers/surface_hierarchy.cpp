#include "spamguv/solvers/surface_hierarchy.hpp"

#include "spamguv/core/option_defaults.hpp"
#include "spamguv/solvers/ch_preconditioner.hpp"

namespace spamguv {

SurfaceHierarchy::~SurfaceHierarchy() {
  for (Mat &p : interp_)
    MatDestroy(&p);
  for (Mat &r : restrict_)
    MatDestroy(&r);
}

PetscErrorCode SurfaceHierarchy::Build(Mat stiff) {
  PC pc;
  Mat a;
  Vec d;
  PetscInt n;
  Mat *interp;
  PushedOptions pushed;
  PetscFunctionBeginUser;
  for (Mat &p : interp_)
    PetscCall(MatDestroy(&p));
  for (Mat &r : restrict_)
    PetscCall(MatDestroy(&r));
  interp_.clear();
  restrict_.clear();
  const MPI_Comm comm = PetscObjectComm((PetscObject)stiff);
  // K's rows sum to zero; 1e-6 of its diagonal makes it definite without weakening a connection
  PetscCall(MatDuplicate(stiff, MAT_COPY_VALUES, &a));
  PetscCall(MatCreateVecs(a, &d, nullptr));
  PetscCall(MatGetDiagonal(a, d));
  PetscCall(VecScale(d, 1e-6));
  PetscCall(MatDiagonalSet(a, d, ADD_VALUES));
  PetscCall(VecDestroy(&d));
  PetscCall(PCCreate(comm, &pc));
  PetscCall(PCSetOptionsPrefix(pc, "ch_hierarchy_"));
  PetscCall(SetSurfaceMultigrid(pc));
  PetscCall(PCSetOperators(pc, a, a));
  PetscCall(PushOptionDefaults(comm, "surface-amg", "ch_hierarchy_", &pushed));
  PetscCall(PCSetFromOptions(pc));
  PetscCall(PopOptionDefaults(&pushed));
  PetscCall(PCSetUp(pc));
  PetscCall(PCGetInterpolations(pc, &n, &interp));
  for (PetscInt l = 0; l + 1 < n; ++l) {
    Mat r;
    interp_.push_back(interp[l]);
    PetscCall(MatTranspose(interp[l], MAT_INITIAL_MATRIX, &r));
    restrict_.push_back(r);
  }
  PetscCall(PetscFree(interp));
  PetscCall(PCDestroy(&pc));
  PetscCall(MatDestroy(&a));
  built_ = true;
  PetscFunctionReturn(0);
}

PetscErrorCode SurfaceHierarchy::Configure(PC pc) const {
  PetscFunctionBeginUser;
  PetscCheck(built_, PetscObjectComm((PetscObject)pc), PETSC_ERR_ORDER,
             "The surface hierarchy is used before it was built");
  const PetscInt levels = Levels();
  PetscCall(PCSetType(pc, PCMG));
  PetscCall(PCMGSetLevels(pc, levels, nullptr));
  for (PetscInt l = 1; l < levels; ++l)
    PetscCall(PCMGSetInterpolation(pc, l, interp_[l - 1]));
  // restriction by an explicit P^T: a product by rows instead of a transposed one (the V-cycle
  // took 10-22% less time; docs/performance.md); the Galerkin products become R A P
  for (PetscInt l = 1; l < levels; ++l)
    PetscCall(PCMGSetRestriction(pc, l, restrict_[l - 1]));
  PetscCall(PCMGSetGalerkin(pc, PC_MG_GALERKIN_PMAT));
  // one symmetric Gauss-Seidel sweep before and after each coarse correction (through spinodal
  // growth at N = 256000 the largest GMRES count was 8.0 against 13.3 with a forward sweep down
  // and a backward one up, for 6% more time; docs/performance.md)
  for (PetscInt l = 1; l < levels; ++l) {
    KSP smoother;
    PC sor;
    PetscCall(PCMGGetSmoother(pc, l, &smoother));
    PetscCall(KSPSetType(smoother, KSPRICHARDSON));
    PetscCall(KSPSetTolerances(smoother, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, 1));
    PetscCall(KSPGetPC(smoother, &sor));
    PetscCall(PCSetType(sor, PCSOR));
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv

#include "spamguv/io/compare_state.hpp"

#include "spamguv/core/checks.hpp"
#include "spamguv/core/common.hpp"
#include "spamguv/io/output.hpp"

#include <petscviewerhdf5.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace spamguv {

static const PetscInt kFormat = 1; // value of the root attribute spamguv_reference

PetscErrorCode CompareStateParams::SetFromOptions(MPI_Comm comm) {
  char f[PETSC_MAX_PATH_LEN];
  PetscBool w = write ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(f, file.c_str(), sizeof(f)));
  PetscOptionsBegin(comm, nullptr, "Reference-state comparison", "spamguv");
  PetscCall(
      PetscOptionsString("-compare_final_state",
                         "HDF5 reference (phi and free energy) that the final state must match "
                         "(empty: none)",
                         nullptr, f, f, sizeof(f), nullptr));
  PetscCall(
      PetscOptionsReal("-compare_final_state_rtol",
                       "Allowed relative difference of the final phi and F from the reference [-]",
                       nullptr, rtol, &rtol, nullptr));
  PetscCall(
      OptionsBoolChecked(PetscOptionsObject, "-compare_final_state_write",
                         "Write the final state as the reference -compare_final_state instead of "
                         "comparing with it",
                         w, &w, nullptr));
  PetscOptionsEnd();
  file = f;
  write = w;
  PetscCall(CheckPositive(comm, "-compare_final_state_rtol", rtol, "(relative)"));
  PetscCheck(!write || !file.empty(), comm, PETSC_ERR_USER_INPUT,
             "Option -compare_final_state_write needs -compare_final_state FILE, the reference to "
             "write");
  PetscFunctionReturn(0);
}

// Rank 0 looks at the reference with HDF5 alone, quietly, so that a bad file gets one message
// naming the option before PETSc's viewer opens it on every rank. n < 0: the particle count is
// not known yet (before the vesicle is built) and is not checked.
static std::string ProbeReference(const std::string &file, PetscInt n) {
  const std::string head = "Option -compare_final_state " + file + ": ";
  const std::string remedy =
      "; a reference is written by the same run with -compare_final_state_write";
  if (access(file.c_str(), R_OK) != 0) {
    const int err = errno;
    return head + "cannot read the reference (" + std::strerror(err) + ")" + remedy;
  }
  if (H5Fis_hdf5(file.c_str()) <= 0) return head + "not an HDF5 file" + remedy;
  QuietHdf5 quiet;
  std::string msg;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    msg = head + "the HDF5 file cannot be opened (truncated or damaged)";
  else if (H5Lexists(f, "phi", H5P_DEFAULT) <= 0)
    msg = head + "the file has no dataset phi" + remedy;
  else {
    for (const char *name : {"free_energy", "time"})
      if (msg.empty() && H5Aexists_by_name(f, "/", name, H5P_DEFAULT) <= 0)
        msg = head + "the file has no root attribute " + name +
              " (a -phi_final_view file holds phi only)" + remedy;
    const long long np = msg.empty() ? Hdf5DatasetSize(f, "/phi") : 0;
    if (np < 0)
      msg = head + "phi is not a readable dataset";
    else if (msg.empty() && n >= 0 && np != n)
      msg = head + "the reference holds " + std::to_string(np) + " values of phi, this run has " +
            std::to_string(n) +
            " particles: the geometry options (-geom_*, -spam_sigma) must be the reference's";
  }
  if (f >= 0) H5Fclose(f);
  return msg;
}

PetscErrorCode FinalStateComparison::SetFromOptions(MPI_Comm comm) {
  PetscFunctionBeginUser;
  PetscCall(p_.SetFromOptions(comm));
  if (!enabled()) PetscFunctionReturn(0);
  // before the run: a reference that cannot serve should not cost the run's time first
  if (p_.write)
    PetscCall(CheckWritable(comm, p_.file + ".tmp", "-compare_final_state"));
  else
    PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_OPEN, [&] { return ProbeReference(p_.file, -1); }));
  PetscFunctionReturn(0);
}

PetscErrorCode FinalStateComparison::Run(const ParticleSet &ps, Vec phi, double energy,
                                         double time) {
  PetscFunctionBeginUser;
  if (!enabled()) PetscFunctionReturn(0);
  if (p_.write)
    PetscCall(Write(ps, phi, energy, time));
  else
    PetscCall(Compare(ps, phi, energy, time));
  PetscFunctionReturn(0);
}

PetscErrorCode FinalStateComparison::Verdict(MPI_Comm comm) const {
  PetscFunctionBeginUser;
  PetscCheck(mismatch_.empty(), comm, PETSC_ERR_NOT_CONVERGED, "%s", mismatch_.c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode FinalStateComparison::Write(const ParticleSet &ps, Vec phi, double energy,
                                           double time) const {
  MPI_Comm comm = ps.comm();
  const std::string tmp = p_.file + ".tmp";
  PetscFunctionBeginUser;
  const PetscInt n = ps.size();
  // written to FILE.tmp and renamed, so that a failed write leaves an older reference as it was
  PetscCall(GuardedWrite(
      comm, "-compare_final_state", tmp, "the reference was not replaced", [&]() -> PetscErrorCode {
        PetscViewer v;
        PetscFunctionBeginUser;
        PetscCall(PetscViewerHDF5Open(comm, tmp.c_str(), FILE_MODE_WRITE, &v));
        PetscCall(PetscObjectSetName((PetscObject)phi, "phi"));
        PetscCall(VecView(phi, v));
        PetscCall(PetscViewerHDF5WriteAttribute(v, "/", "spamguv_reference", PETSC_INT, &kFormat));
        PetscCall(PetscViewerHDF5WriteAttribute(v, "/", "free_energy", PETSC_REAL, &energy));
        PetscCall(PetscViewerHDF5WriteAttribute(v, "/", "time", PETSC_REAL, &time));
        PetscCall(PetscViewerHDF5WriteAttribute(v, "/", "particles", PETSC_INT, &n));
        PetscCall(Provenance{}.Write(v)); // the options that made it
        PetscCall(PetscViewerDestroy(&v));
        PetscFunctionReturn(0);
      }));
  PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_WRITE, [&]() -> std::string {
    if (std::rename(tmp.c_str(), p_.file.c_str()) == 0) return "";
    return "Option -compare_final_state: cannot rename " + tmp + " to " + p_.file + ": " +
           std::strerror(errno);
  }));
  PetscCall(PetscPrintf(
      comm, "  reference written to %s: N = %" PetscInt_FMT ", t = %g us, free energy %.17g\n",
      p_.file.c_str(), n, time, energy));
  PetscFunctionReturn(0);
}

// |a - b| / |b|, or |a - b| where b is 0
static double Relative(double a, double b) {
  return std::abs(a - b) / (b != 0 ? std::abs(b) : 1.0);
}

PetscErrorCode FinalStateComparison::Compare(const ParticleSet &ps, Vec phi, double energy,
                                             double time) {
  MPI_Comm comm = ps.comm();
  const char *file = p_.file.c_str();
  PetscViewer v;
  Vec ref;
  double e_ref = 0.0, t_ref = 0.0;
  PetscFunctionBeginUser;
  // the file is looked at again: it may have changed during the run, and N is known now
  PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_UNEXPECTED,
                        [&] { return ProbeReference(p_.file, ps.size()); }));
  PetscCall(PetscViewerHDF5Open(comm, file, FILE_MODE_READ, &v));
  PetscCall(PetscViewerHDF5ReadAttribute(v, "/", "free_energy", PETSC_REAL, nullptr, &e_ref));
  PetscCall(PetscViewerHDF5ReadAttribute(v, "/", "time", PETSC_REAL, nullptr, &t_ref));
  // the same global particle order on any number of ranks (docs/architecture.md), so the
  // reference loads into phi's layout whatever the ranks of the run that wrote it
  PetscCall(VecDuplicate(phi, &ref));
  PetscCall(PetscObjectSetName((PetscObject)ref, "phi"));
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = VecLoad(ref, v);
  PetscCall(PetscPopErrorHandler());
  PetscCall(PetscViewerDestroy(&v));
  if (ierr) PetscCall(VecDestroy(&ref));
  PetscCheck(
      !ierr, comm, PETSC_ERR_FILE_READ,
      "Option -compare_final_state %s: cannot read the dataset phi (truncated or damaged file)",
      file);
  PetscReal nref, ndiff, ninf;
  PetscCall(VecNorm(ref, NORM_2, &nref));
  if (PetscIsInfOrNanReal(nref) || !std::isfinite(e_ref)) PetscCall(VecDestroy(&ref));
  PetscCheck(!PetscIsInfOrNanReal(nref) && std::isfinite(e_ref), comm, PETSC_ERR_FILE_UNEXPECTED,
             "Option -compare_final_state %s: the reference's phi or free energy is not finite",
             file);
  PetscCall(VecAYPX(ref, -1.0, phi)); // ref = phi - ref
  PetscCall(VecNorm(ref, NORM_2, &ndiff));
  PetscCall(VecNorm(ref, NORM_INFINITY, &ninf));
  PetscCall(VecDestroy(&ref));
  const double dphi = ndiff / (nref > 0 ? nref : 1.0), de = Relative(energy, e_ref);
  char buf[PETSC_MAX_PATH_LEN + 512];
  if (std::abs(time - t_ref) > 1e-9 * std::max(1.0, std::abs(t_ref))) {
    std::snprintf(buf, sizeof(buf),
                  "Option -compare_final_state %s: the run ended at t = %.10g us, the reference at "
                  "%.10g us (give the reference's -ts_max_time)",
                  file, time, t_ref);
    mismatch_ = buf;
  } else if (!(dphi <= p_.rtol && de <= p_.rtol)) {
    std::snprintf(buf, sizeof(buf),
                  "Option -compare_final_state %s: the final state differs from the reference "
                  "beyond -compare_final_state_rtol %g: phi by %.3e (relative 2-norm; largest "
                  "|difference| %.3e), the free energy %.10g by %.3e (reference %.10g)",
                  file, p_.rtol, dphi, (double)ninf, energy, de, e_ref);
    mismatch_ = buf;
  } else
    PetscCall(PetscPrintf(comm,
                          "  final state against the reference %s: phi differs by %.3e (relative "
                          "2-norm; largest |difference| %.3e), the free energy by %.3e (relative): "
                          "within -compare_final_state_rtol %g\n",
                          file, dphi, (double)ninf, de, p_.rtol));
  PetscFunctionReturn(0);
}

} // namespace spamguv

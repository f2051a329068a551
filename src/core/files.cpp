#include "spamguv/core/files.hpp"

#include "spamguv/core/errors.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace spamguv {

long long Hdf5DatasetSize(long long file, const char *path) {
  const hid_t d = H5Dopen2((hid_t)file, path, H5P_DEFAULT);
  if (d < 0) return -1;
  const hid_t sp = H5Dget_space(d);
  const long long n = H5Sget_simple_extent_npoints(sp);
  H5Sclose(sp);
  H5Dclose(d);
  return n;
}

PetscErrorCode CheckOnRoot(MPI_Comm comm, PetscErrorCode code,
                           const std::function<std::string()> &check) {
  PetscMPIInt rank;
  char msg[PETSC_MAX_PATH_LEN + 256] = "";
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  if (!rank) PetscCall(PetscStrncpy(msg, check().c_str(), sizeof(msg)));
  PetscCallMPI(MPI_Bcast(msg, sizeof(msg), MPI_CHAR, 0, comm));
  PetscCheck(!msg[0], comm, code, "%s", msg);
  PetscFunctionReturn(0);
}

PetscErrorCode CheckWritable(MPI_Comm comm, const std::string &path, const char option[]) {
  PetscFunctionBeginUser;
  PetscCall(CheckOnRoot(comm, PETSC_ERR_FILE_WRITE, [&]() -> std::string {
    const bool existed = access(path.c_str(), F_OK) == 0;
    FILE *fp = std::fopen(path.c_str(), "a");
    if (!fp)
      return std::string("Option ") + option + ": cannot write " + path + ": " +
             std::strerror(errno);
    std::fclose(fp);
    if (!existed) std::remove(path.c_str());
    return "";
  }));
  PetscFunctionReturn(0);
}

PetscErrorCode GuardedWrite(MPI_Comm comm, const char option[], const std::string &path,
                            const std::string &kept, const std::function<PetscErrorCode()> &write) {
  PetscFunctionBeginUser;
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = write();
  PetscCall(PetscPopErrorHandler());
  if (ierr) {
    MarkFileWriteFailed();
    const char *text = nullptr;
    PetscErrorMessage(ierr, &text, nullptr);
    SETERRQ(
        comm, PETSC_ERR_FILE_WRITE,
        "Option %s: writing %s failed (%s: is the disk full, or a file-size limit reached?); %s",
        option, path.c_str(), text ? text : "I/O error", kept.c_str());
  }
  PetscFunctionReturn(0);
}

} // namespace spamguv

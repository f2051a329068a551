// Helpers shared by every file a run reads or writes: HDF5 without its own error printing, the
// size of a dataset, checks made on rank 0 for all ranks, and writes whose failure is reported
// naming the option, the file and what was kept.
#pragma once

#include <hdf5.h>
#include <petscsys.h>

#include <functional>
#include <string>

namespace spamguv {

/// HDF5's error-stack printing off while it lives: every failure is reported in spamguv's words.
class QuietHdf5 {
public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5 &) = delete;
  QuietHdf5 &operator=(const QuietHdf5 &) = delete;

private:
  H5E_auto2_t func_ = nullptr;
  void *data_ = nullptr;
};

/// The number of values of the dataset at path in an open HDF5 file; -1 when it is not there.
long long Hdf5DatasetSize(long long file, const char *path);

/// Runs check on rank 0; a non-empty message it returns fails every rank with that message and
/// the error code.
PetscErrorCode CheckOnRoot(MPI_Comm comm, PetscErrorCode code,
                           const std::function<std::string()> &check);
/// Fails on every rank, naming the option, unless rank 0 can open path for appending.
PetscErrorCode CheckWritable(MPI_Comm comm, const std::string &path, const char option[]);
/// Runs write (an HDF5 write of path) and turns a failure inside it (a full disk, a file-size
/// limit, an I/O error) into one clear error naming the option, the file and what is kept.
PetscErrorCode GuardedWrite(MPI_Comm comm, const char option[], const std::string &path,
                            const std::string &kept, const std::function<PetscErrorCode()> &write);

} // namespace spamguv

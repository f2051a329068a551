// What a user sees when a run cannot go on: one line for an error in the input (an option out of
// range, a file that is not what it should be, a run that stopped with a remedy), the full PETSc
// traceback only for errors that point to the program itself or under -debug_errors / -info; and
// at the end of a run, the options the user gave that nothing read, each with the reason.
#pragma once

#include <petscsys.h>

namespace spamguv {

/// Pushes the error handler that prints input errors as one line ("spamguv: error: ...") and
/// remembers the command line's options for WarnUnusedOptions. Call once after initialisation.
PetscErrorCode InstallErrorReporting(int argc, char **argv);
/// Whether the last error was an input error (already printed as one line).
bool InputErrorReported();
/// Whether that input error was raised on every rank (so that the ranks can finalise together).
bool InputErrorCollective();
/// A write of an HDF5 file failed part-way (a full disk): closing that file at the end, as
/// MPI_Finalize would, writes an end-of-file it never reached and destroys the earlier outputs.
/// After this, main exits without finalising.
void MarkFileWriteFailed();
bool FileWriteFailed();
/// For each option the user gave on the command line that the run did not read: a warning line
/// with what would read it (a scene, a part, a study). Collective.
PetscErrorCode WarnUnusedOptions(MPI_Comm comm);
/// Why a run did not read option (name with its dash): the part of spamguv that reads it.
const char *UnusedOptionReason(const char *name);

} // namespace spamguv

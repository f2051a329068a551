// The settings each solver is built with, kept in the files options/defaults/NAME.opts (compiled
// in, one per solver; docs/theory.md 7.3 says why each is what it is). A solver pushes its file's
// options under its prefix before its SetFromOptions, where they are set only if the command line
// or the scene did not set them, and pops them after, so that no other solver of the run sees
// them and an entry the solver does not read (a one-rank run's parallel settings) is not left.
#pragma once

#include <petscsys.h>

#include <string>
#include <vector>

namespace spamguv {

/// Splits one line of an options file into `-option` and its value (the rest of the line); a
/// `#` starts a comment. *key is empty for a blank or comment line.
void SplitOptionLine(std::string line, std::string *key, std::string *value);

/// An option's name in an options file: '-' and at least one more character, not a digit (so
/// that '-1' is read as a value, not a name).
bool IsOptionName(const std::string &key);

/// The text of options/defaults/NAME.opts as compiled in (nullptr: no such file).
const char *OptionDefaultsText(const std::string &name);

/// The options the pushes set, to be popped.
using PushedOptions = std::vector<std::string>;

/// Sets each option of options/defaults/NAME.opts under prefix (nullptr: none) that is not set
/// yet and appends its name to *pushed.
PetscErrorCode PushOptionDefaults(MPI_Comm comm, const std::string &name, const char *prefix,
                                  PushedOptions *pushed);
/// Removes the options in *pushed from the database and empties it.
PetscErrorCode PopOptionDefaults(PushedOptions *pushed);

} // namespace spamguv

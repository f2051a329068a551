#include "spamguv/core/option_defaults.hpp"

#include <cctype>
#include <sstream>

namespace spamguv {

void SplitOptionLine(std::string line, std::string *key, std::string *value) {
  const auto hash = line.find('#');
  if (hash != std::string::npos) line.erase(hash);
  std::istringstream ls(line);
  key->clear();
  value->clear();
  if (!(ls >> *key)) return;
  std::getline(ls >> std::ws, *value);
  while (!value->empty() && std::isspace((unsigned char)value->back()))
    value->pop_back();
}

bool IsOptionName(const std::string &key) {
  return key.size() > 1 && key[0] == '-' && !std::isdigit((unsigned char)key[1]);
}

PetscErrorCode PushOptionDefaults(MPI_Comm comm, const std::string &name, const char *prefix,
                                  PushedOptions *pushed) {
  PetscFunctionBeginUser;
  const char *text = OptionDefaultsText(name);
  PetscCheck(text, comm, PETSC_ERR_PLIB, "No options/defaults/%s.opts compiled in", name.c_str());
  std::istringstream in(text);
  std::string line, key, value;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    SplitOptionLine(line, &key, &value);
    if (key.empty()) continue;
    PetscCheck(IsOptionName(key), comm, PETSC_ERR_PLIB,
               "options/defaults/%s.opts:%d: expected '-option [value]'", name.c_str(), lineno);
    const std::string full = "-" + std::string(prefix ? prefix : "") + key.substr(1);
    PetscBool set;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, full.c_str(), &set));
    if (set) continue;
    PetscCall(PetscOptionsSetValue(nullptr, full.c_str(), value.empty() ? nullptr : value.c_str()));
    pushed->push_back(full);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode PopOptionDefaults(PushedOptions *pushed) {
  PetscFunctionBeginUser;
  for (const auto &name : *pushed)
    PetscCall(PetscOptionsClearValue(nullptr, name.c_str()));
  pushed->clear();
  PetscFunctionReturn(0);
}

} // namespace spamguv

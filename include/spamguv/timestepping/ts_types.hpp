// What each registered -ts_type does with the functions a problem gives it. PETSc does not say
// which of IFunction and RHSFunction a type calls, nor whether it keeps to the step it is given:
// the types are found out by stepping u' = -u with each of them (docs/theory.md 7.4), so that a
// run picks the formulation the type uses, or refuses it before its first step.
#pragma once

#include <petscts.h>

#include <string>
#include <vector>

namespace spamguv {

struct TsTypeTraits {
  std::string type;
  bool implicit = false;      ///< right answer with an IFunction and its IJacobian only
  bool shell = false;         ///< ... also with a MATSHELL Jacobian and a PCSHELL preconditioner
  bool lu = false;            ///< ... also with an LU factorisation of its assembled Jacobian
  bool rhs = false;           ///< right answer with an RHSFunction and its RHSJacobian only
  bool imex = false;          ///< right answer with u' = -u split between the IFunction and the RHS
  bool solves_states = false; ///< Newton's unknown is a state of u (a step or stage value)
  /// Why a formulation fails: PETSc's message, or what the probe saw ("left u unchanged", "ended
  /// at t = ... instead of 0.1"), for the implicit, shell and RHS probes.
  std::string implicit_failure, shell_failure, lu_failure, rhs_failure;
  /// Why the type is refused whatever the formulation ("" if it is not).
  std::string refusal;
};

/// The names in PETSc's TSList, in registration order.
PetscErrorCode RegisteredTsTypes(std::vector<std::string> *types);

/// Probes type (cached per type). A type PETSc registers for another problem form (second-order
/// systems, split Hamiltonians, multirate splits, steady states) is refused without stepping it,
/// since some of them dereference functions that a first-order problem does not set.
PetscErrorCode ProbeTsType(const std::string &type, TsTypeTraits *traits);

/// Whether ts's type and subtype step right under -ts_adapt_type basic and give it an error
/// estimate (at a tight tolerance the steps shrink), with an RHSFunction (rhs) or an IFunction:
/// *failure is "" if so, else why not.
PetscErrorCode ProbeAdaptivity(TS ts, bool rhs, std::string *failure);

/// The stability boundary c of ts's explicit scheme (its type and subtype) on the negative real
/// axis: a step is stable on u' = lambda u for real lambda < 0 while |lambda| dt < c. Found from
/// the amplification factor of one step of the probe. 0 if the type cannot be probed.
PetscErrorCode ExplicitStabilityBoundary(TS ts, double *c);

} // namespace spamguv

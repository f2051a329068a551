// GoogleTest entry point that initialises PETSc and SLEPc around the tests.
#include "spamguv/core/common.hpp"

#include <cstdlib>
#include <gtest/gtest.h>
#include <slepcsys.h>

int main(int argc, char **argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // the tests never use the user's vesicle cache; the cache tests give directories of their own
  setenv("SPAMGUV_CACHE", "none", 1);
  PetscCall(SlepcInitialize(&argc, &argv, nullptr, nullptr));
  PetscCall(spamguv::RegisterLogEvents());
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank != 0) { // one report per run
    auto &listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int result = RUN_ALL_TESTS();
  PetscCall(SlepcFinalize());
  return result;
}

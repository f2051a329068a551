// GoogleTest entry point that initialises PETSc and SLEPc around the tests.
#include "spamguv/common.hpp"

#include <gtest/gtest.h>
#include <slepcsys.h>

int main(int argc, char **argv) {
  ::testing::InitGoogleTest(&argc, argv);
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

// The MPI tier's main: MPI for the life of the tests (parallel/communicator.hpp),
// GoogleTest's output from rank 0 only.
#include <gtest/gtest.h>

#include "lamina/parallel/communicator.hpp"

int main(int argc, char** argv) {
  lamina::ParallelSession mpi(argc, argv);
  testing::InitGoogleTest(&argc, argv);
  if (!lamina::Communicator::world().root()) {
    auto& listeners = testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  return RUN_ALL_TESTS();
}

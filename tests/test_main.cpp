// The tests' main: the process settings `craft` applies at startup (core/compute.h), so that
// in-process training and inference run as they do under the CLI.

#include <gtest/gtest.h>

#include "core/compute.h"

int main(int argc, char** argv) {
  craft::configure_allocator();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

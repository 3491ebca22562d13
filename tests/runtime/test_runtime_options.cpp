// Runtime::load's checks of RuntimeOptions, which come before any bundle file is read.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "craft/runtime.h"

namespace craft::runtime {
namespace {

// Options are checked before the bundle is read: a thread count of a million (a typo) or a
// deadline that is no period is refused, naming the option, and nothing starts.
TEST(RuntimeOptions, OutOfRangeOptionsAreRefusedBeforeLoading) {
  std::unique_ptr<Runtime> rt;
  RuntimeOptions options;
  options.threads = 1000000;
  Status s = Runtime::load("/nonexistent-bundle", options, &rt);
  EXPECT_EQ(s.code, StatusCode::kInvalidArgument) << s.message;
  EXPECT_NE(s.message.find("RuntimeOptions::threads: expected an integer in [1, 4096], found "
                           "1000000"),
            std::string::npos)
      << s.message;
  options.threads = 1;
  for (const double deadline : {0.0, -1.0, std::nan("")}) {
    options.deadline_ms = deadline;
    s = Runtime::load("/nonexistent-bundle", options, &rt);
    EXPECT_EQ(s.code, StatusCode::kInvalidArgument) << deadline;
    EXPECT_NE(s.message.find("deadline_ms"), std::string::npos) << s.message;
  }
  EXPECT_EQ(rt, nullptr);
}

}  // namespace
}  // namespace craft::runtime

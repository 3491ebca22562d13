// run_process: exit status and output, a time limit that ends the program and what it started,
// a program that cannot be started.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>

#include "core/error.h"
#include "core/process.h"

namespace craft {
namespace {

TEST(RunProcess, ReturnsTheExitStatusAndBothOutputStreams) {
  const ProcessResult r = run_process({"sh", "-c", "echo out; echo err >&2; exit 3"}, 10.0);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.signal, 0);
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.output, "out\nerr\n");
}

TEST(RunProcess, StdinIsEmpty) {
  const ProcessResult r = run_process({"sh", "-c", "cat; echo done"}, 10.0);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.output, "done\n");
}

TEST(RunProcess, ATimeoutKillsTheProgramAndWhatItStarted) {
  const auto start = std::chrono::steady_clock::now();
  // The shell waits for a child of its own: both are in the killed group.
  const ProcessResult r = run_process({"sh", "-c", "sleep 30 & wait"}, 0.3);
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.exit_code, -1);
  EXPECT_EQ(r.signal, SIGKILL);
  EXPECT_LT(waited_s, 5.0);
}

TEST(RunProcess, AProgramThatCannotStartIsAnErrorNamingIt) {
  try {
    run_process({"craft-no-such-program"}, 10.0);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("craft-no-such-program: cannot start"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace craft

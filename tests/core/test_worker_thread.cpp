#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "core/worker_thread.h"

namespace craft {
namespace {

TEST(WorkerThread, RunsJobsOffTheCallingThreadOneAtATime) {
  WorkerThread worker;
  EXPECT_FALSE(worker.pending());
  worker.wait();  // nothing pending: returns at once
  const std::thread::id caller = std::this_thread::get_id();
  std::thread::id ran_on;
  int runs = 0;
  for (int i = 0; i < 3; ++i) {
    worker.submit([&] {
      ran_on = std::this_thread::get_id();
      ++runs;
    });
    EXPECT_TRUE(worker.pending());
    worker.wait();
    EXPECT_FALSE(worker.pending());
    EXPECT_EQ(runs, i + 1);
  }
  EXPECT_NE(ran_on, caller);
}

TEST(WorkerThread, WaitBlocksUntilTheJobIsDone) {
  WorkerThread worker;
  std::atomic<bool> release{false};
  std::atomic<bool> finished{false};
  worker.submit([&] {
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    finished = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(finished);  // the job is held, so the submit did not run it inline
  std::thread releaser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    release = true;
  });
  worker.wait();
  EXPECT_TRUE(finished);
  releaser.join();
}

TEST(WorkerThread, WaitRethrowsTheJobsErrorAndDiscardDropsIt) {
  WorkerThread worker;
  worker.submit([] { throw std::runtime_error("query failed"); });
  try {
    worker.wait();
    FAIL() << "the job's error was not rethrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "query failed");
  }
  EXPECT_FALSE(worker.pending());
  worker.submit([] { throw std::runtime_error("dropped"); });
  EXPECT_NO_THROW(worker.discard());
  worker.submit([] {});
  EXPECT_NO_THROW(worker.wait());  // an earlier error does not leak into a later job
}

TEST(WorkerThread, SubmitWhilePendingIsRefused) {
  WorkerThread worker;
  worker.submit([] { std::this_thread::sleep_for(std::chrono::milliseconds(10)); });
  EXPECT_THROW(worker.submit([] {}), std::logic_error);
  worker.wait();
}

TEST(WorkerThread, DestructionLetsARunningJobFinish) {
  std::atomic<bool> finished{false};
  {
    WorkerThread worker;
    worker.submit([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      finished = true;
    });
  }
  EXPECT_TRUE(finished);
}

}  // namespace
}  // namespace craft

#pragma once
// One long-lived background thread that runs one job at a time, so that work can overlap a
// control loop without starting a thread per job (the policy's chunk prefetch). The standard
// library has std::async, which starts a thread per call; no Debian package offers a
// single-slot worker smaller than a thread pool, hence this class.

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace craft {

class WorkerThread {
 public:
  WorkerThread();
  /// Lets a running job finish (its result and any error are dropped), then joins.
  ~WorkerThread();
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

  /// Starts `job` on the thread. Throws std::logic_error when a job is still pending.
  void submit(std::function<void()> job);
  /// True from submit() until wait() or discard() returns.
  bool pending() const { return pending_; }
  /// Blocks until the pending job is done and rethrows what it threw; returns at once when
  /// nothing is pending.
  void wait();
  /// As wait(), but drops the job's error: for a result nobody will read.
  void discard();

 private:
  void run();
  /// Blocks until the job is done; returns its error (null when none).
  std::exception_ptr finish();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::function<void()> job_;
  std::exception_ptr error_;
  bool has_job_ = false;
  bool done_ = false;
  bool stop_ = false;
  bool pending_ = false;  ///< owner-thread view: submitted, not yet waited for
  std::thread thread_;    ///< last: starts after the state above is initialised
};

}  // namespace craft

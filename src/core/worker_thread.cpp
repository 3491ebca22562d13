#include "core/worker_thread.h"

#include <stdexcept>
#include <utility>

namespace craft {

WorkerThread::WorkerThread() : thread_([this] { run(); }) {}

WorkerThread::~WorkerThread() {
  discard();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void WorkerThread::submit(std::function<void()> job) {
  if (pending_) throw std::logic_error("WorkerThread::submit: a job is still pending");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = std::move(job);
    error_ = nullptr;
    done_ = false;
    has_job_ = true;
  }
  pending_ = true;
  wake_.notify_all();
}

std::exception_ptr WorkerThread::finish() {
  if (!pending_) return nullptr;
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait(lock, [this] { return done_; });
  pending_ = false;
  return std::exchange(error_, nullptr);
}

void WorkerThread::wait() {
  if (const std::exception_ptr error = finish()) std::rethrow_exception(error);
}

void WorkerThread::discard() {
  finish();
}

void WorkerThread::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return has_job_ || stop_; });
    if (stop_) return;
    std::function<void()> job = std::move(job_);
    has_job_ = false;
    lock.unlock();
    std::exception_ptr error;
    try {
      job();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    error_ = error;
    done_ = true;
    wake_.notify_all();
  }
}

}  // namespace craft

#pragma once
// Progress for long work: a redrawn bar with rate and ETA on a terminal, plain lines every 5 s
// otherwise (CI logs, Slurm) and a last one "done in <time>" with the count reached, written to
// stderr so stdout stays machine-readable.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace craft {

/// "12.5 step/s" at one unit per second or more, "42.0 s/rollout" below.
std::string format_rate(double units_per_s, const std::string& unit);

class Progress {
 public:
  /// `total` units of work named `unit` ("step", "episode"). Quiet when `enabled` is false.
  Progress(std::string label, int64_t total, std::string unit = "it", bool enabled = true);
  ~Progress();

  /// Units already complete before this process started (a resumed run): the bar counts them,
  /// the rate and ETA do not, so a resumed run's ETA is not inflated by work it never did.
  void start_at(int64_t done);
  /// Marks `done` units complete; `note` is shown after the bar ("loss 0.231").
  void update(int64_t done, const std::string& note = "");
  /// The final line, "... N/M unit ... done in <elapsed>", with the count reached so far.
  void finish(const std::string& note = "");

  double elapsed_s() const;
  /// Units completed per second since construction, excluding start_at()'s units.
  double rate_per_s() const;

 private:
  void draw(bool final_line);

  std::string label_;
  std::string unit_;
  int64_t total_;
  int64_t done_ = 0;
  int64_t initial_ = 0;
  std::string note_;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace craft

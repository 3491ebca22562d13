#include "core/progress.h"

#include <unistd.h>

#include <algorithm>

#include "core/text.h"

namespace craft {

namespace {
constexpr double kLogInterval_s = 5.0;
}  // namespace

std::string format_rate(double units_per_s, const std::string& unit) {
  char text[96];
  if (units_per_s >= 1.0 || units_per_s <= 0.0) {
    std::snprintf(text, sizeof text, "%.1f %s/s", units_per_s, unit.c_str());
  } else {
    // Slow work (a 30 s rollout) would read "0.0 rollout/s"; the time per unit says more.
    return format_duration(1.0 / units_per_s) + "/" + unit;
  }
  return text;
}

Progress::Progress(std::string label, int64_t total, std::string unit, bool enabled)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(std::max<int64_t>(total, 1)),
      enabled_(enabled),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (enabled_ && tty_ && !finished_ && done_ > 0) std::fputc('\n', stderr);
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::start_at(int64_t done) {
  initial_ = std::clamp<int64_t>(done, 0, total_);
  done_ = std::max(done_, initial_);
}

double Progress::rate_per_s() const {
  const double elapsed = elapsed_s();
  const int64_t done_here = std::max<int64_t>(done_ - initial_, 0);
  return elapsed > 0 ? static_cast<double>(done_here) / elapsed : 0.0;
}

void Progress::update(int64_t done, const std::string& note) {
  done_ = std::min(done, total_);
  note_ = note;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  // A terminal redraws at 10 Hz; a log file gets a line every few seconds, so it shows the work
  // going on without filling up.
  // The end is drawn at once on a terminal; a log gets it from finish(), as its "done" line.
  if (since < (tty_ ? 0.1 : kLogInterval_s) && (done_ < total_ || !tty_)) return;
  last_draw_ = now;
  draw(false);
}

void Progress::finish(const std::string& note) {
  if (finished_) return;
  finished_ = true;
  if (!note.empty()) note_ = note;
  if (enabled_) draw(true);
}

void Progress::draw(bool final_line) {
  const double elapsed = elapsed_s();
  const double fraction = static_cast<double>(done_) / static_cast<double>(total_);
  const double rate = rate_per_s();
  const double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : -1.0;
  char stats[200];
  std::snprintf(stats, sizeof stats, "%lld/%lld %s  %s  %s %s", static_cast<long long>(done_),
                static_cast<long long>(total_), unit_.c_str(), format_rate(rate, unit_).c_str(),
                final_line ? "done in" : "ETA",
                format_duration(final_line ? elapsed : eta).c_str());
  if (tty_) {
    constexpr int kWidth = 28;
    const int filled = static_cast<int>(fraction * kWidth);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.append(static_cast<size_t>(kWidth - filled), '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %3.0f%% %s  %s", label_.c_str(), bar.c_str(),
                 fraction * 100.0, stats, note_.c_str());
    if (final_line) std::fputc('\n', stderr);
  } else {
    std::fprintf(stderr, "%s: %3.0f%% %s%s%s\n", label_.c_str(), fraction * 100.0, stats,
                 note_.empty() ? "" : "  ", note_.c_str());
  }
  std::fflush(stderr);
}

}  // namespace craft

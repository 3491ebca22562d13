// craft::recorder::Recorder (include/craft/recorder.h): the appends queue their copies; one
// writer thread hands them to the EpisodeAppender and flushes the file on its interval.

#include "craft/recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

#include "core/error.h"
#include "core/text.h"
#include "domain/episode.h"
#include "recorder/episode_appender.h"
#include "recorder/episode_layout.h"
#include "recorder/stream_clock.h"

namespace craft::recorder {

namespace {

using Clock = std::chrono::steady_clock;

/// One append, copied: tactile samples, a control step (qpos | qvel | action) or a frame.
struct Item {
  enum Kind { kTactile, kStep, kFrame } kind = kTactile;
  int64_t camera = 0;
  std::vector<double> times_s;
  std::vector<float> values;
  std::vector<uint8_t> rgb;
  int64_t bytes() const {
    return static_cast<int64_t>(times_s.size() * 8 + values.size() * 4 + rgb.size());
  }
};

Status invalid(std::string message) {
  return {StatusCode::kInvalidArgument, std::move(message)};
}

/// body(), with any exception (an allocation, a thread that cannot start) as a Status: nothing
/// throws across the API.
template <class Body>
Status guarded(const std::string& path, Body body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    return {StatusCode::kIoError, path + ": " + e.what()};
  } catch (...) {
    return {StatusCode::kIoError, path + ": an unknown error"};
  }
}

bool all_finite(const float* values, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) return false;
  }
  return true;
}

/// "<field>: expected distinct, non-empty names, found ..." or "".
std::string names_problem(const char* field, const std::vector<std::string>& names) {
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (n.empty() || !seen.insert(n).second) {
      return std::string(field) + ": expected distinct, non-empty names, found " +
             (n.empty() ? std::string("an empty one") : "\"" + n + "\" twice");
    }
  }
  return "";
}

std::string names_problem(const Robot& robot, const Skin& skin) {
  for (const std::string& p : {names_problem("robot.joint_names", robot.joint_names),
                               names_problem("robot.action_names", robot.action_names),
                               names_problem("skin.names", skin.names)}) {
    if (!p.empty()) return p;
  }
  std::vector<std::string> cameras;
  for (const Camera& c : robot.cameras) cameras.push_back(c.name);
  return names_problem("robot.cameras", cameras);
}

std::string layout_problem(const Robot& robot, const Skin& skin, const RecorderOptions& options) {
  const int64_t joints = static_cast<int64_t>(robot.joint_names.size());
  if (joints < 1) return "robot.joint_names: expected at least one joint, found none";
  const std::string names = names_problem(robot, skin);
  if (!names.empty()) return names;
  if (!options.torque_condition.empty() && options.torque_condition != "sufficient" &&
      options.torque_condition != "insufficient") {
    return "options.torque_condition: expected \"sufficient\", \"insufficient\" or \"\", found \"" +
           options.torque_condition + "\"";
  }
  const size_t actions =
      robot.action_names.empty() ? robot.joint_names.size() : robot.action_names.size();
  if (actions < 1) return "robot.action_names: expected at least one action, found none";
  for (const Camera& c : robot.cameras) {
    if (c.name.empty() || c.height < 1 || c.width < 1) {
      return "robot.cameras: expected a name and a size >= 1 x 1, found \"" + c.name + "\" " +
             std::to_string(c.height) + " x " + std::to_string(c.width);
    }
  }
  if (!(options.control_rate_hz > 0) || !std::isfinite(options.control_rate_hz)) {
    return "options.control_rate_hz: expected a rate > 0 Hz, found " +
           number_text(options.control_rate_hz);
  }
  if (!(options.flush_interval_s > 0) || !(options.clock_jump_s > 0)) {
    return "options.flush_interval_s, clock_jump_s: expected > 0 s, found " +
           number_text(options.flush_interval_s) + ", " + number_text(options.clock_jump_s);
  }
  if (options.image_gzip_level < 0 || options.image_gzip_level > 9) {
    return "options.image_gzip_level: expected 0-9, found " +
           std::to_string(options.image_gzip_level);
  }
  if (skin.sensors == 0) return "";
  if (skin.taxels < 1 || (skin.axes != 1 && skin.axes != 3) || !(skin.rate_hz > 0) ||
      !std::isfinite(skin.rate_hz)) {
    return "skin: expected taxels >= 1, axes 1 or 3 and a rate > 0 Hz, found " +
           std::to_string(skin.taxels) + " taxels, " + std::to_string(skin.axes) + " axes, " +
           number_text(skin.rate_hz) + " Hz";
  }
  const auto layout = static_cast<int64_t>(skin.layout_mm.size());
  if (!all_finite(skin.layout_mm.data(), layout)) {
    return "skin.layout_mm: expected finite positions, found NaN or Inf";
  }
  if (layout == 0 && skin.taxels != 1 && skin.taxels != kMagnetometersPerSensor) {
    return "skin.layout_mm: expected the taxel positions ([M, 2] or [S, M, 2], mm): required for " +
           std::to_string(skin.taxels) +
           " taxels per sensor (only 1 or 5 have a default), found none";
  }
  if (layout != 0 && layout != skin.taxels * 2 && layout != skin.sensors * skin.taxels * 2) {
    return "skin.layout_mm: expected [M, 2] or [S, M, 2] values (" +
           std::to_string(skin.taxels * 2) + " or " +
           std::to_string(skin.sensors * skin.taxels * 2) + "), found " + std::to_string(layout);
  }
  if (!skin.names.empty() && static_cast<int64_t>(skin.names.size()) != skin.sensors) {
    return "skin.names: expected " + std::to_string(skin.sensors) + " names, found " +
           std::to_string(skin.names.size());
  }
  return "";
}

EpisodeLayout make_layout(const Robot& robot, const Skin& skin, const RecorderOptions& options) {
  EpisodeLayout layout;
  Episode& h = layout.header;
  h.sim = options.sim;
  h.control_rate_hz = options.control_rate_hz;
  h.torque_condition = options.torque_condition;
  h.task = options.task;
  h.joint_names = robot.joint_names;
  h.action_names = robot.action_names;
  layout.joints = static_cast<int64_t>(robot.joint_names.size());
  layout.actions =
      robot.action_names.empty() ? layout.joints : static_cast<int64_t>(robot.action_names.size());
  for (const Camera& c : robot.cameras) layout.cameras.push_back({c.name, c.height, c.width});
  layout.image_gzip_level = options.image_gzip_level;
  layout.frame_wait_s = options.clock_jump_s;
  if (skin.sensors > 0) {
    h.tactile_rate_hz = skin.rate_hz;
    h.tactile_names = skin.names;
    layout.tactile_sample_shape = {skin.sensors, skin.taxels};
    if (skin.axes == 3) layout.tactile_sample_shape.push_back(3);
    if (!skin.layout_mm.empty()) {
      const bool shared = static_cast<int64_t>(skin.layout_mm.size()) == skin.taxels * 2;
      h.tactile_layout_mm = shared ? NdArray<float>({skin.taxels, 2})
                                   : NdArray<float>({skin.sensors, skin.taxels, 2});
      h.tactile_layout_mm.data = skin.layout_mm;
    }
  }
  return layout;
}

/// "labels: expected ..., found ..." when `labels` are not one per step of 0, 1 or 2; "".
std::string labels_problem(const std::vector<uint8_t>& labels, int64_t steps) {
  if (labels.empty()) return "";
  if (static_cast<int64_t>(labels.size()) != steps) {
    return "labels: expected " + std::to_string(steps) + " (one per control step), found " +
           std::to_string(labels.size());
  }
  for (size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] >= kNumAffordances) {
      return "labels: expected 0 (no-contact), 1 (success) or 2 (failure), found " +
             std::to_string(labels[i]) + " at [" + std::to_string(i) + "]";
    }
  }
  return "";
}

}  // namespace

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return "success";
    case Outcome::kFailure:
      return "failure";
    default:
      return "unknown";
  }
}

struct Recorder::Impl {
  std::string path;
  RecorderOptions options;
  Episode header;                ///< the file's attributes and names (EpisodeLayout::header)
  int64_t tactile_values = 0;    ///< per sample
  double tactile_rate_hz = 0.0;  ///< the skin's nominal rate
  int64_t joints = 0;
  int64_t actions = 0;
  std::vector<Camera> cameras;
  std::unique_ptr<EpisodeAppender> appender;  ///< the writer thread's, until close()

  std::mutex mutex;
  std::condition_variable work;
  std::condition_variable space;
  std::deque<Item> queue;
  int64_t queued_bytes = 0;
  int64_t peak_queued_bytes = 0;
  int64_t waits = 0;
  bool stopping = false;
  bool closed = false;
  Status failure;  ///< the writer's, once it failed
  std::unique_ptr<StreamClock> tactile_clock;
  StreamClock control_clock{"control", 0.5};
  std::vector<StreamClock> camera_clocks;
  std::thread writer;

  /// Waits (holding `lock` between waits) until `bytes` fit the queue; kClosed, or the writer's
  /// failure, instead. A stream's clock is checked after it, so that the queue keeps its order.
  Status admit(int64_t bytes, std::unique_lock<std::mutex>& lock);
  void push(Item item);
  void run();
  void apply(Item& item);
  Status finish(const Closing& closing, RecordingReport* report);
  RecordingReport report() const;
};

Recorder::Recorder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Recorder::~Recorder() {
  if (impl_ && !impl_->closed) close({});
}

const std::string& Recorder::path() const {
  return impl_->path;
}

Status Recorder::open(const std::string& path, const Robot& robot, const Skin& skin,
                      const RecorderOptions& options, std::unique_ptr<Recorder>* out) {
  if (!out) return invalid("Recorder::open: out is null");
  const std::string problem = layout_problem(robot, skin, options);
  if (!problem.empty()) return invalid(path + ": " + problem);
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->options = options;
  EpisodeLayout layout = make_layout(robot, skin, options);
  impl->header = layout.header;
  impl->joints = layout.joints;
  impl->actions = layout.actions;
  impl->cameras = robot.cameras;
  impl->tactile_values = skin.sensors * skin.taxels * skin.axes;
  impl->tactile_rate_hz = skin.rate_hz;
  if (skin.sensors > 0) {
    impl->tactile_clock = std::make_unique<StreamClock>("tactile", options.clock_jump_s);
  }
  impl->control_clock = StreamClock("control", options.clock_jump_s);
  for (const Camera& c : robot.cameras) {
    impl->camera_clocks.emplace_back("camera " + c.name, options.clock_jump_s);
  }
  try {
    impl->appender = std::make_unique<EpisodeAppender>(path, std::move(layout));
  } catch (const std::exception& e) {
    return {StatusCode::kIoError, e.what()};
  }
  Impl* raw = impl.get();
  return guarded(path, [&]() -> Status {
    raw->writer = std::thread([raw] { raw->run(); });
    out->reset(new Recorder(std::move(impl)));
    return {};
  });
}

Status Recorder::Impl::admit(int64_t bytes, std::unique_lock<std::mutex>& lock) {
  if (!closed && failure.ok() && queued_bytes > 0 &&
      queued_bytes + bytes > options.queue_limit_bytes) {
    ++waits;
    space.wait(lock, [&] {
      return closed || !failure.ok() || queued_bytes == 0 ||
             queued_bytes + bytes <= options.queue_limit_bytes;
    });
  }
  if (closed) return {StatusCode::kClosed, path + ": the recorder is closed"};
  return failure;
}

void Recorder::Impl::push(Item item) {
  queued_bytes += item.bytes();
  peak_queued_bytes = std::max(peak_queued_bytes, queued_bytes);
  queue.push_back(std::move(item));
  work.notify_one();
}

Status Recorder::append_tactile(const double* times_s, const float* values, int64_t samples) {
  return guarded(impl_->path, [&]() -> Status {
    Impl& m = *impl_;
    if (!m.tactile_clock) return invalid(m.path + ": append_tactile: the recording has no skin");
    if (samples < 0 || (samples > 0 && (!times_s || !values))) {
      return invalid(m.path + ": append_tactile: expected samples >= 0 with times and values");
    }
    if (!all_finite(values, samples * m.tactile_values)) {
      return invalid(m.path + ": append_tactile: expected finite values, found NaN or Inf");
    }
    Item item;
    item.kind = Item::kTactile;
    std::unique_lock<std::mutex> lock(m.mutex);
    const Status admitted = m.admit(samples * (8 + 4 * m.tactile_values), lock);
    if (!admitted.ok()) return admitted;
    std::string refusal;
    for (int64_t i = 0; i < samples; ++i) {
      if (!m.tactile_clock->accept(times_s[i])) {
        if (refusal.empty()) refusal = m.tactile_clock->refusal(times_s[i]);
        continue;
      }
      item.times_s.push_back(times_s[i]);
      item.values.insert(item.values.end(), values + i * m.tactile_values,
                         values + (i + 1) * m.tactile_values);
    }
    if (!item.times_s.empty()) m.push(std::move(item));
    if (!refusal.empty()) return invalid(m.path + ": " + refusal + " (refused)");
    return {};
  });
}

Status Recorder::append_step(double time_s, const float* qpos, const float* qvel,
                             const float* action) {
  return guarded(impl_->path, [&]() -> Status {
    Impl& m = *impl_;
    if (!qpos || !qvel || !action) {
      return invalid(m.path +
                     ": append_step: expected qpos, qvel and action, found a null pointer");
    }
    Item item;
    item.kind = Item::kStep;
    item.times_s = {time_s};
    item.values.assign(qpos, qpos + m.joints);
    item.values.insert(item.values.end(), qvel, qvel + m.joints);
    item.values.insert(item.values.end(), action, action + m.actions);
    if (!all_finite(item.values.data(), static_cast<int64_t>(item.values.size()))) {
      return invalid(m.path +
                     ": append_step: expected finite qpos, qvel and action, found NaN or Inf");
    }
    std::unique_lock<std::mutex> lock(m.mutex);
    const Status admitted = m.admit(item.bytes(), lock);
    if (!admitted.ok()) return admitted;
    if (!m.control_clock.accept(time_s)) {
      return invalid(m.path + ": " + m.control_clock.refusal(time_s) + " (refused)");
    }
    m.push(std::move(item));
    return {};
  });
}

Status Recorder::append_frame(int64_t camera, double time_s, const uint8_t* rgb) {
  return guarded(impl_->path, [&]() -> Status {
    Impl& m = *impl_;
    if (camera < 0 || camera >= static_cast<int64_t>(m.cameras.size()) || !rgb) {
      return invalid(m.path + ": append_frame: expected a camera index below " +
                     std::to_string(m.cameras.size()) + " and pixels, found " +
                     std::to_string(camera) + (rgb ? "" : " and null"));
    }
    const Camera& c = m.cameras[static_cast<size_t>(camera)];
    Item item;
    item.kind = Item::kFrame;
    item.camera = camera;
    item.times_s = {time_s};
    item.rgb.assign(rgb, rgb + c.height * c.width * 3);
    std::unique_lock<std::mutex> lock(m.mutex);
    const Status admitted = m.admit(item.bytes(), lock);
    if (!admitted.ok()) return admitted;
    StreamClock& clock = m.camera_clocks[static_cast<size_t>(camera)];
    if (!clock.accept(time_s)) return invalid(m.path + ": " + clock.refusal(time_s) + " (refused)");
    m.push(std::move(item));
    return {};
  });
}

void Recorder::Impl::apply(Item& item) {
  switch (item.kind) {
    case Item::kTactile:
      appender->add_tactile(item.times_s.data(), item.values.data(),
                            static_cast<int64_t>(item.times_s.size()));
      break;
    case Item::kStep: {
      const float* v = item.values.data();
      appender->add_step(item.times_s[0], v, v + joints, v + 2 * joints);
      break;
    }
    case Item::kFrame:
      appender->add_frame(item.camera, item.times_s[0], std::move(item.rgb));
      break;
  }
}

void Recorder::Impl::run() {
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options.flush_interval_s));
  auto last_flush = Clock::now();
  hdf5::silence_errors();
  std::unique_lock<std::mutex> lock(mutex);
  while (true) {
    const auto ready = [&] { return !queue.empty() || stopping; };
    if (failure.ok()) {
      work.wait_until(lock, last_flush + interval, ready);
    } else {
      work.wait(lock, ready);  // failed: only drains what is appended until close()
    }
    std::deque<Item> batch;
    batch.swap(queue);
    const bool stop = stopping;
    const bool failed = !failure.ok();
    lock.unlock();
    int64_t bytes = 0;
    Status error;
    try {
      for (Item& item : batch) {
        bytes += item.bytes();
        if (!failed) apply(item);
      }
      if (!failed && Clock::now() - last_flush >= interval) {
        appender->flush();
        last_flush = Clock::now();
      }
    } catch (const std::exception& e) {
      error = {StatusCode::kIoError, e.what()};
    }
    batch.clear();
    lock.lock();
    if (!error.ok() && failure.ok()) failure = error;
    queued_bytes -= bytes;
    space.notify_all();
    if (stop && queue.empty()) return;
  }
}

Status Recorder::close(const Closing& closing, RecordingReport* report) {
  return guarded(impl_->path, [&]() -> Status {
    Impl& m = *impl_;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      if (m.closed) return {StatusCode::kClosed, m.path + ": the recorder is closed"};
      m.closed = true;
      m.stopping = true;
    }
    m.work.notify_all();
    m.space.notify_all();
    m.writer.join();
    if (!m.failure.ok()) return m.failure;
    return m.finish(closing, report);
  });
}

RecordingReport Recorder::Impl::report() const {
  RecordingReport r;
  r.steps = control_clock.samples();
  r.duration_s = static_cast<double>(r.steps) / options.control_rate_hz;
  r.peak_queued_bytes = peak_queued_bytes;
  r.waits = waits;
  const double end_s = control_clock.last_s();
  auto add = [&](const StreamClock& c) {
    StreamReport s{
        c.name(),          c.samples(), c.first_s(), c.last_s(),
        c.largest_gap_s(), c.refused(), c.jumps(),   r.steps > 0 ? end_s - c.last_s() : 0.0};
    if (s.stopped_before_end_s > options.clock_jump_s) {
      r.warnings.push_back(s.name + " stopped " + number_text(s.stopped_before_end_s) +
                           " s before the last control step (its last sample at " +
                           number_text(s.last_s) + " s)");
    }
    if (s.jumps > 0) {
      r.warnings.push_back(s.name + ": " + std::to_string(s.jumps) + " gaps longer than " +
                           number_text(options.clock_jump_s) + " s (the longest " +
                           number_text(s.largest_gap_s) + " s)");
    }
    if (s.refused > 0) {
      r.warnings.push_back(s.name + ": " + std::to_string(s.refused) +
                           " samples refused (their time went back or was not finite)");
    }
    r.streams.push_back(std::move(s));
  };
  if (tactile_clock) add(*tactile_clock);
  add(control_clock);
  for (const StreamClock& c : camera_clocks) add(c);
  return r;
}

Status Recorder::Impl::finish(const Closing& closing, RecordingReport* out) {
  RecordingReport r;
  FileEnding ending;
  Status status;
  try {
    r = report();
    appender->finish();
    r.frames_repeated = appender->frames_repeated();
    r.frames_skipped = appender->frames_skipped();
    appender.reset();
    if (r.steps == 0) {
      std::remove(path.c_str());
      return invalid(path +
                     ": no control step was recorded, and an episode needs one: the file "
                     "is removed");
    }
    const std::string labels = labels_problem(closing.labels, r.steps);
    if (!labels.empty()) {
      status = invalid(path + ": " + labels + "; the file is closed without labels");
    } else {
      ending.labels = closing.labels;
      ending.labels_source = closing.labels_source;
    }
    if (tactile_clock && tactile_clock->samples() == 0) {
      ending.drop_tactile = true;
      ending.craft_format = written_format_version(header, {});
      r.warnings.push_back("tactile: the skin sent no sample; the file holds no tactile stream");
    }
    if (closing.outcome != Outcome::kUnknown) ending.outcome = outcome_name(closing.outcome);
    ending.attributes = closing.attributes;
    auto rate = [&](const StreamClock* clock, const char* attribute, double nominal_hz) {
      const double median_hz = clock ? clock->median_rate_hz() : 0.0;
      if (median_hz > 0 && std::abs(median_hz - nominal_hz) > 0.2 * nominal_hz) {
        ending.rates_hz[attribute] = median_hz;
        r.warnings.push_back(clock->name() + " came at " + number_text(median_hz) +
                             " Hz (median), not the nominal " + number_text(nominal_hz) +
                             " Hz: the file says " + number_text(median_hz) + " Hz");
      }
    };
    rate(tactile_clock.get(), "tactile_rate_hz", tactile_rate_hz);
    rate(&control_clock, "control_rate_hz", options.control_rate_hz);
    write_ending(path, ending);
  } catch (const std::exception& e) {
    return {StatusCode::kIoError, e.what()};
  }
  if (out) *out = std::move(r);
  return status;
}

}  // namespace craft::recorder

// craft_record_load: a robot's streams into the recorder (include/craft/recorder.h), each from
// its own thread at its own rate, paced in real time or faster. Reports each stream's append
// latency (median, p99, max), the samples appended against those in the file's report, the
// process's peak memory (and its memory before the recorder opened: the libraries alone) and
// the file's size, as JSON on stdout (docs/benchmarks.md).
//
//   craft_record_load --out F.hdf5 --seconds 600 [--speed 1] [--skin 2x5x1@1000]
//                     [--cameras 1@480x640@30] [--joints 14] [--control-hz 50] [--gzip 1]
//                     [--queue-mb 256]
//
// --speed 0 runs every stream as fast as the recorder takes it. The frames are a flat colour
// with a moving square, so that deflate keeps an hour of them on an ordinary disk.

#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "core/config.h"
#include "craft/recorder.h"

namespace {

namespace rec = craft::recorder;
using Clock = std::chrono::steady_clock;

/// Append latencies in 1 µs bins up to 100 ms (the last bin holds the rest).
class LatencyHistogram {
 public:
  void add(Clock::duration d) {
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(d).count();
    ++bins_[static_cast<size_t>(std::clamp<int64_t>(us, 0, kBins - 1))];
    max_us_ = std::max<int64_t>(max_us_, us);
    ++count_;
  }
  double percentile_ms(double p) const {
    const auto target = static_cast<int64_t>(p * static_cast<double>(count_));
    int64_t seen = 0;
    for (int64_t b = 0; b < kBins; ++b) {
      seen += bins_[static_cast<size_t>(b)];
      if (seen > target) return static_cast<double>(b) / 1000.0;
    }
    return static_cast<double>(kBins) / 1000.0;
  }
  craft::Json json() const {
    return {{"appends", count_},
            {"p50_ms", percentile_ms(0.5)},
            {"p99_ms", percentile_ms(0.99)},
            {"max_ms", static_cast<double>(max_us_) / 1000.0}};
  }

 private:
  static constexpr int64_t kBins = 100000;
  std::vector<int64_t> bins_ = std::vector<int64_t>(kBins, 0);
  int64_t max_us_ = 0;
  int64_t count_ = 0;
};

struct Args {
  std::string out;
  double seconds = 10.0;
  double speed = 1.0;
  std::string skin = "2x5x1@1000";
  std::string cameras = "1@480x640@30";
  int64_t joints = 14;
  double control_hz = 50.0;
  int gzip = 1;
  double queue_mb = 256.0;
};

/// Runs `count` ticks at `rate_hz` (scaled by speed; 0 = unpaced), calling tick(i, t_s).
template <class Tick>
void paced(int64_t count, double rate_hz, double speed, Clock::time_point start, Tick tick) {
  for (int64_t i = 0; i < count; ++i) {
    const double t_s = static_cast<double>(i) / rate_hz;
    if (speed > 0) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(t_s / speed)));
    }
    tick(i, t_s);
  }
}

/// Frame `i`: a flat colour with a 32 px white square that moves 4 px a frame.
void paint_frame(std::vector<uint8_t>& frame, int64_t i, int64_t height, int64_t width) {
  std::fill(frame.begin(), frame.end(), static_cast<uint8_t>(i % 200));
  const int64_t side = std::min<int64_t>(32, std::min(height, width));
  const int64_t x0 = (i * 4) % std::max<int64_t>(1, width - side + 1);
  for (int64_t y = 0; y < side; ++y) {
    std::fill_n(frame.begin() + (y * width + x0) * 3, side * 3, uint8_t{255});
  }
}

/// A /proc/self/status field in kB: VmHWM (peak resident) or VmRSS (now).
int64_t status_kb(const char* field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(field, 0) == 0) return std::stoll(line.substr(std::string(field).size()));
  }
  return -1;
}

int run(const Args& a) {
  const int64_t baseline_kb = status_kb("VmRSS:");  // the libraries loaded, before any recording
  int64_t sensors = 0, taxels = 0, axes = 1, cameras = 0, height = 0, width = 0;
  double skin_hz = 0, fps = 0;
  if (std::sscanf(a.skin.c_str(), "%ldx%ldx%ld@%lf", &sensors, &taxels, &axes, &skin_hz) != 4 ||
      std::sscanf(a.cameras.c_str(), "%ld@%ldx%ld@%lf", &cameras, &height, &width, &fps) != 4) {
    std::cerr << "craft_record_load: --skin SxMxA@HZ and --cameras N@HxW@FPS\n";
    return 2;
  }
  rec::Robot robot;
  for (int64_t j = 0; j < a.joints; ++j) robot.joint_names.push_back("j" + std::to_string(j));
  for (int64_t c = 0; c < cameras; ++c)
    robot.cameras.push_back({"cam" + std::to_string(c), height, width});
  std::vector<float> layout_mm;  // a row of taxels 4 mm apart
  for (int64_t m = 0; m < taxels; ++m) layout_mm.insert(layout_mm.end(), {4.0f * m, 0.0f});
  rec::Skin skin{sensors, taxels, axes, {}, layout_mm, skin_hz};
  rec::RecorderOptions options;
  options.control_rate_hz = a.control_hz;
  options.image_gzip_level = a.gzip;
  options.queue_limit_bytes = static_cast<int64_t>(a.queue_mb * 1e6);
  std::unique_ptr<rec::Recorder> recorder;
  rec::Status status = rec::Recorder::open(a.out, robot, skin, options, &recorder);
  if (!status.ok()) {
    std::cerr << "craft_record_load: " << status.message << "\n";
    return 1;
  }
  std::atomic<int64_t> failures{0};
  auto checked = [&](const rec::Status& s) {
    if (!s.ok() && failures++ == 0) std::cerr << "craft_record_load: " << s.message << "\n";
  };
  LatencyHistogram tactile_latency, control_latency, camera_latency;
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  threads.emplace_back([&] {
    std::vector<float> sample(static_cast<size_t>(sensors * taxels * axes), 40.0f);
    paced(static_cast<int64_t>(a.seconds * skin_hz), skin_hz, a.speed, start,
          [&](int64_t i, double t) {
            sample[0] = static_cast<float>(i % 100);
            const auto t0 = Clock::now();
            checked(recorder->append_tactile(&t, sample.data(), 1));
            tactile_latency.add(Clock::now() - t0);
          });
  });
  for (int64_t c = 0; c < cameras; ++c) {
    threads.emplace_back([&, c] {
      std::vector<uint8_t> frame(static_cast<size_t>(height * width * 3), 0);
      paced(static_cast<int64_t>(a.seconds * fps), fps, a.speed, start, [&](int64_t i, double t) {
        paint_frame(frame, i, height, width);
        const auto t0 = Clock::now();
        checked(recorder->append_frame(c, t, frame.data()));
        if (c == 0) camera_latency.add(Clock::now() - t0);
      });
    });
  }
  std::vector<float> q(static_cast<size_t>(a.joints), 0.1f);
  paced(static_cast<int64_t>(a.seconds * a.control_hz), a.control_hz, a.speed, start,
        [&](int64_t i, double t) {
          q[0] = static_cast<float>(i % 1000) * 1e-3f;
          const auto t0 = Clock::now();
          checked(recorder->append_step(t, q.data(), q.data(), q.data()));
          control_latency.add(Clock::now() - t0);
        });
  for (auto& t : threads) t.join();
  rec::RecordingReport report;
  status = recorder->close({}, &report);
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (!status.ok()) {
    std::cerr << "craft_record_load: " << status.message << "\n";
    return 1;
  }
  struct stat st {};
  ::stat(a.out.c_str(), &st);
  craft::Json streams = craft::Json::array();
  for (const auto& s : report.streams) {
    streams.push_back({{"name", s.name}, {"samples", s.samples}, {"refused", s.refused}});
  }
  const craft::Json out = {{"seconds", a.seconds},
                           {"speed", a.speed},
                           {"wall_s", wall_s},
                           {"steps", report.steps},
                           {"streams", streams},
                           {"append_failures", failures.load()},
                           {"latency",
                            {{"tactile", tactile_latency.json()},
                             {"control", control_latency.json()},
                             {"camera", camera_latency.json()}}},
                           {"peak_queued_mb", static_cast<double>(report.peak_queued_bytes) / 1e6},
                           {"writer_waits", report.waits},
                           {"peak_rss_mb", static_cast<double>(status_kb("VmHWM:")) / 1024.0},
                           {"rss_before_open_mb", static_cast<double>(baseline_kb) / 1024.0},
                           {"file_mb", static_cast<double>(st.st_size) / 1e6},
                           {"frames_repeated", report.frames_repeated},
                           {"frames_skipped", report.frames_skipped},
                           {"warnings", report.warnings}};
  std::cout << out.dump(2) << "\n";
  return failures.load() == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app("Streams a robot's recording into the recorder and reports its costs");
  app.add_option("--out", a.out, "the episode file to write")->required();
  app.add_option("--seconds", a.seconds, "seconds of recording");
  app.add_option("--speed", a.speed, "pace: 1 real time, 4 four times faster, 0 unpaced");
  app.add_option("--skin", a.skin, "SxMxA@HZ: sensors x taxels x axes at a rate");
  app.add_option("--cameras", a.cameras, "N@HxW@FPS: N cameras of H x W at a frame rate");
  app.add_option("--joints", a.joints, "joints (and commands) per control step");
  app.add_option("--control-hz", a.control_hz, "control rate");
  app.add_option("--gzip", a.gzip, "deflate level of the frames (0 raw)");
  app.add_option("--queue-mb", a.queue_mb, "appended data not yet written before appends wait");
  CLI11_PARSE(app, argc, argv);
  return run(a);
}

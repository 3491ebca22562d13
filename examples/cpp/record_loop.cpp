// A robot's recording, as a program outside the CRAFT tree writes it: it includes
// <craft/recorder.h> and links libcraft_recorder alone (find_package(craft) or pkg-config
// craft-recorder). A stand-in 7-joint arm with a 1 x 16 x 3 skin at 400 Hz and a wrist camera
// at 30 fps: each stream appends from its own thread, at its own rate; yours reads its drivers.
//
//   record_loop OUT.hdf5 [--seconds S]

#include <craft/recorder.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace rec = craft::recorder;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// Calls tick(t_s) every 1 / rate_hz seconds until `stop`.
template <class Tick>
void every(double rate_hz, Clock::time_point start, const std::atomic<bool>& stop, Tick tick) {
  for (long i = 0; !stop; ++i) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(i / rate_hz)));
    tick(since(start));
  }
}

bool report(const rec::Status& status) {
  if (!status.ok()) std::fprintf(stderr, "record_loop: %s\n", status.message.c_str());
  return status.ok();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: record_loop OUT.hdf5 [--seconds S]\n");
    return 2;
  }
  const double seconds =
      argc >= 4 && std::string(argv[2]) == "--seconds" ? std::atof(argv[3]) : 2.0;
  rec::Robot robot{{"j1", "j2", "j3", "j4", "j5", "j6", "gripper"}, {}, {{"wrist", 48, 64}}};
  std::vector<float> layout_mm;
  for (int m = 0; m < 16; ++m) layout_mm.insert(layout_mm.end(), {4.7f * (m % 4), 4.7f * (m / 4)});
  const rec::Skin skin{1, 16, 3, {"xela"}, layout_mm, 400.0};
  std::unique_ptr<rec::Recorder> recorder;
  if (!report(rec::Recorder::open(argv[1], robot, skin, {}, &recorder))) return 1;

  std::atomic<bool> stop{false};
  const auto start = Clock::now();
  std::thread skin_thread([&] {
    std::vector<float> sample(16 * 3, 50.0f);
    every(400.0, start, stop, [&](double t) { recorder->append_tactile(&t, sample.data(), 1); });
  });
  std::thread camera_thread([&] {
    std::vector<uint8_t> frame(48 * 64 * 3, 128);
    every(30.0, start, stop, [&](double t) { recorder->append_frame(0, t, frame.data()); });
  });
  std::vector<float> qpos(7, 0.1f), qvel(7, 0.0f);
  every(50.0, start, stop, [&](double t) {
    recorder->append_step(t, qpos.data(), qvel.data(), qpos.data());  // hold: command = qpos
    if (t >= seconds) stop = true;
  });
  skin_thread.join();
  camera_thread.join();
  rec::RecordingReport done;
  if (!report(recorder->close({rec::Outcome::kSuccess}, &done))) return 1;
  std::printf("%s: %lld steps (%.1f s)", argv[1], static_cast<long long>(done.steps),
              done.duration_s);
  for (const auto& s : done.streams)
    std::printf(", %s %lld", s.name.c_str(), static_cast<long long>(s.samples));
  std::printf("\n");
  for (const auto& w : done.warnings) std::printf("  warning: %s\n", w.c_str());
  return 0;
}

// A robot's control loop around CRAFT's runtime, as a program outside the CRAFT tree writes it:
// it includes <craft/runtime.h> and links libcraft_runtime alone (find_package(craft) or
// pkg-config craft-runtime). A stand-in robot gives it joints, camera frames and a tactile
// stream of the bundle's sizes; yours reads its drivers in read_robot() and sends the command
// where send() is.
//
//   robot_loop BUNDLE [--seconds S]

#include <craft/runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace rt = craft::runtime;

/// What the stand-in robot sensed in one control period.
struct Readings {
  std::vector<float> qpos, qvel, tactile;
  std::vector<std::vector<uint8_t>> frames;
  std::vector<rt::CameraImage> images;
};

/// The bundle's joints at rest, a tactile stream with some noise at its rate, and a grey frame
/// of each camera at its recorded size.
void read_robot(const rt::RuntimeInfo& info, int64_t step, Readings& r) {
  const auto joints = info.joint_names.size();
  r.qpos.assign(joints, 0.0f);
  r.qvel.assign(joints, 0.0f);
  const auto per_step =
      static_cast<int64_t>(std::lround(info.tactile_rate_hz / info.control_rate_hz));
  r.tactile.resize(static_cast<size_t>(per_step * info.tactile_channels));
  for (size_t i = 0; i < r.tactile.size(); ++i) {
    r.tactile[i] =
        50.0f + 0.5f * static_cast<float>(std::sin(0.7 * static_cast<double>(i + step * 13)));
  }
  r.frames.resize(info.cameras.size());
  r.images.resize(info.cameras.size());
  for (size_t c = 0; c < info.cameras.size(); ++c) {
    int64_t height = 48, width = 64;
    for (const rt::CameraSpec& spec : info.robot_cameras) {
      if (spec.name == info.cameras[c] && spec.height > 0) {
        height = spec.height;
        width = spec.width;
      }
    }
    r.frames[c].assign(static_cast<size_t>(height * width * 3), 128);
    r.images[c] = {r.frames[c].data(), height, width};
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: robot_loop BUNDLE [--seconds S]\n");
    return 2;
  }
  double seconds = 1.0;
  if (argc == 4 && std::string(argv[2]) == "--seconds") seconds = std::atof(argv[3]);
  rt::RuntimeOptions options;
  options.threads = 1;
  std::unique_ptr<rt::Runtime> runtime;
  if (const rt::Status s = rt::Runtime::load(argv[1], options, &runtime); !s.ok()) {
    std::fprintf(stderr, "robot_loop: %s\n", s.message.c_str());
    return 1;
  }
  const rt::RuntimeInfo& info = runtime->info();
  std::printf("%s: %zu joints, %lld actions, %zu cameras, policy %s, recovery %s, safety %s\n",
              info.bundle_dir.c_str(), info.joint_names.size(),
              static_cast<long long>(info.action_dim), info.cameras.size(), info.policy.c_str(),
              info.recovery.c_str(), info.safety.c_str());
  runtime->reset();
  rt::StepResult result = runtime->make_result();
  Readings readings;
  const auto period = std::chrono::duration<double>(1.0 / info.control_rate_hz);
  const auto steps = static_cast<int64_t>(seconds * info.control_rate_hz);
  std::vector<double> latencies_ms;
  auto next = std::chrono::steady_clock::now();
  for (int64_t k = 0; k < steps; ++k) {
    read_robot(info, k, readings);
    rt::Observation obs;
    obs.time_s = static_cast<double>(k) / info.control_rate_hz;
    obs.qpos = readings.qpos.empty() ? nullptr : readings.qpos.data();
    obs.qvel = readings.qvel.empty() ? nullptr : readings.qvel.data();
    obs.num_joints = static_cast<int64_t>(readings.qpos.size());
    obs.tactile = readings.tactile.data();
    obs.tactile_samples = static_cast<int64_t>(readings.tactile.size()) / info.tactile_channels;
    obs.images = readings.images.data();
    obs.num_images = static_cast<int64_t>(readings.images.size());
    obs.nominal_action = readings.qpos.size() == static_cast<size_t>(info.action_dim)
                             ? readings.qpos.data()  // a controller that holds still
                             : nullptr;
    if (const rt::Status s = runtime->step(obs, &result); !s.ok()) {
      std::fprintf(stderr, "robot_loop: step %lld: %s\n", static_cast<long long>(k),
                   s.message.c_str());
      return 1;
    }
    // send(result.action): result.mode says who drives (policy, recovery, await_reset).
    latencies_ms.push_back(result.latency_ms);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  std::sort(latencies_ms.begin(), latencies_ms.end());
  const double p50 = latencies_ms.empty() ? 0.0 : latencies_ms[latencies_ms.size() / 2];
  std::printf("%lld steps at %g Hz: mode %s, z %d, step p50 %.3f ms\n",
              static_cast<long long>(steps), info.control_rate_hz, rt::mode_name(result.mode),
              result.z, p50);
  return 0;
}

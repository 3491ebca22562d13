// A robot's control program in miniature: it includes craft/runtime.h and links craft_runtime
// alone (tests/runtime/CMakeLists.txt), which proves that header and library are the whole of
// what a robot needs. Usage: runtime_only [BUNDLE [STEPS]].
// Without a bundle it checks that a missing one is refused with kNotFound, naming the folder;
// with one it loads it, resets and steps it STEPS times (default 50) with the robot at rest,
// and fails unless every step succeeds with a finite command.
#include <craft/runtime.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace rt = craft::runtime;

namespace {

int fail(const std::string& message) {
  std::fprintf(stderr, "runtime_only: %s\n", message.c_str());
  return 1;
}

int check_missing_bundle() {
  const std::string missing = "/nonexistent/craft-bundle";
  std::unique_ptr<rt::Runtime> runtime;
  const rt::Status status = rt::Runtime::load(missing, {}, &runtime);
  if (status.code != rt::StatusCode::kNotFound) {
    return fail("a missing bundle: expected kNotFound, found code " +
                std::to_string(static_cast<int>(status.code)) + " (" + status.message + ")");
  }
  if (status.message.find(missing) == std::string::npos) {
    return fail("a missing bundle: expected the message to name " + missing + ", found '" +
                status.message + "'");
  }
  std::printf("runtime_only: a missing bundle is refused: %s\n", status.message.c_str());
  return 0;
}

int step_bundle(const std::string& bundle, int steps) {
  std::unique_ptr<rt::Runtime> runtime;
  rt::Status status = rt::Runtime::load(bundle, {}, &runtime);
  if (!status.ok()) return fail("load: " + status.message);
  const rt::RuntimeInfo& info = runtime->info();
  if (!(status = runtime->reset()).ok()) return fail("reset: " + status.message);
  const auto per_step =
      static_cast<int64_t>(std::lround(info.tactile_rate_hz / info.control_rate_hz));
  std::vector<float> qpos(static_cast<size_t>(info.action_dim), 0.0f);
  std::vector<float> tactile(static_cast<size_t>(per_step) * 2 * 5, 0.0f);
  std::vector<uint8_t> pixels(48 * 64 * 3, 128);
  std::vector<rt::CameraImage> images(info.cameras.size(), rt::CameraImage{pixels.data(), 48, 64});
  rt::StepResult result = runtime->make_result();
  for (int k = 0; k < steps; ++k) {
    rt::Observation observation;
    observation.time_s = k / info.control_rate_hz;
    observation.qpos = qpos.data();
    observation.tactile = tactile.data();
    observation.tactile_samples = per_step;
    observation.nominal_action = qpos.data();
    observation.images = images.data();
    observation.num_images = static_cast<int64_t>(images.size());
    if (!(status = runtime->step(observation, &result)).ok()) {
      return fail("step " + std::to_string(k) + ": " + status.message);
    }
    for (const float a : result.action) {
      if (!std::isfinite(a)) return fail("step " + std::to_string(k) + ": a non-finite command");
    }
  }
  std::printf("runtime_only: %d steps of %s (estimator %s, policy %s), mode %s, z %d\n", steps,
              bundle.c_str(), info.estimator.c_str(), info.policy.c_str(),
              rt::mode_name(result.mode), result.z);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 3) {
    std::fprintf(stderr, "usage: runtime_only [BUNDLE [STEPS]]\n");
    return 2;
  }
  if (argc == 1) return check_missing_bundle();
  return step_bundle(argv[1], argc == 3 ? std::stoi(argv[2]) : 50);
}

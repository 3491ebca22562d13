// craft_runtime_replay: feeds a recorded episode through the robot runtime, step by step, as a
// robot's control process would, and reports the affordance timeline and step latencies. It links
// craft_runtime alone: the example of what a robot integration needs.
//
//   craft_runtime_replay BUNDLE EPISODE.hdf5 [--threads N] [--reset-after S] [--realtime]
//                        [--trace FILE.csv]
//
// --trace writes every step's result, one CSV row per step (step, time_s, mode, z, the
// probabilities, the smoothed ones, the flags, the action), floats as exact float32 text.
//
// --realtime paces the steps at the episode's control rate, as a robot's loop is paced: work
// the runtime runs beside the loop (the policy's chunk prefetch) then gets the wall time it
// would get on the robot, and a step that overruns its period delays the next one.
//
// The recording does not react to the runtime's commands (open loop): this measures perception
// and timing on real data, not task success. The episode's recorded actions stand in for an
// external controller's commands; a learned policy gets the recorded camera frames, and its
// commands are compared with the recorded ones (on its own demonstrations this is the
// policy's open-loop error; a large one points at a train/deploy mismatch).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/fs.h"
#include "core/loop_pacer.h"
#include "core/stats.h"
#include "core/text.h"
#include "craft/runtime.h"
#include "datasets/episode.h"

namespace {

using namespace craft;

int usage(const char* message) {
  std::fprintf(stderr,
               "craft_runtime_replay: %s\n"
               "usage: craft_runtime_replay BUNDLE EPISODE.hdf5 [--threads N] [--reset-after S] "
               "[--realtime] [--trace FILE.csv]\n",
               message);
  return 2;
}

struct Args {
  std::string bundle;
  std::string episode;
  int threads = 1;
  double reset_after_s = 1.0;  ///< simulated operator: torque reset this long after the hold
  bool realtime = false;       ///< pace the steps at the control rate
  std::string trace;           ///< per-step CSV, or "" for none
};

/// The CSV header of --trace for `action_dim` joints.
std::string trace_header(int64_t action_dim) {
  std::string header =
      "step,time_s,mode,z,p_no_contact,p_success,p_failure,s_no_contact,"
      "s_success,s_failure,flags";
  for (int64_t j = 0; j < action_dim; ++j) header += ",action_" + std::to_string(j);
  return header + "\n";
}

/// One --trace row; %.9g round-trips a float32.
std::string trace_row(int64_t t, double time_s, const runtime::StepResult& r) {
  char buffer[64];
  std::string row = std::to_string(t);
  std::snprintf(buffer, sizeof buffer, ",%.17g,%s,%d", time_s, runtime::mode_name(r.mode), r.z);
  row += buffer;
  for (const auto* values : {&r.z_probabilities, &r.z_smoothed}) {
    for (float p : *values) {
      std::snprintf(buffer, sizeof buffer, ",%.9g", static_cast<double>(p));
      row += buffer;
    }
  }
  row += "," + std::to_string(r.flags);
  for (float a : r.action) {
    std::snprintf(buffer, sizeof buffer, ",%.9g", static_cast<double>(a));
    row += buffer;
  }
  return row + "\n";
}

/// Refuses an episode the bundle cannot step: no tactile stream, another joint count, or a
/// camera the policy needs missing.
void check_episode(const Episode& ep, const runtime::RuntimeInfo& info, const std::string& path) {
  if (!ep.has_tactile()) throw Error(path + ": /observations/tactile: expected tactile data");
  const std::vector<int64_t>& expected = info.tactile_sample_shape;
  const std::vector<int64_t> found(ep.tactile.shape.begin() + 1, ep.tactile.shape.end());
  // Field vectors replay into a bundle of the same skin's magnitudes, reduced as version-1
  // readers reduced them.
  const bool vectors_for_magnitudes = expected.size() == 2 && found.size() == 3 &&
                                      found[0] == expected[0] && found[1] == expected[1];
  if (found != expected && !vectors_for_magnitudes) {
    throw Error(path + ": /observations/tactile: expected [N, " + shape_string(expected).substr(1) +
                " samples (the bundle's skin), found " + shape_string(ep.tactile.shape));
  }
  const auto joints = static_cast<int64_t>(info.joint_names.size());
  if (joints == 0) return;  // a bundle without joints takes none of them
  if (ep.qpos.dim(1) != joints) {
    throw Error(path + ": /observations/qpos: expected " + std::to_string(joints) +
                " joints (the bundle's: " + names_text(info.joint_names) + "), found " +
                std::to_string(ep.qpos.dim(1)));
  }
  if (ep.action.dim(1) != info.action_dim && info.action_dim > 0) {
    throw Error(path + ": /action: expected " + std::to_string(info.action_dim) +
                " action entries (the bundle's: " + names_text(info.action_names) + "), found " +
                std::to_string(ep.action.dim(1)));
  }
  // Unnamed joints are taken in the bundle's order; named ones must be the bundle's.
  if (!ep.joint_names.empty() && ep.joint_names != info.joint_names) {
    throw Error(path + ": /observations/joint_names: expected the bundle's joints (" +
                names_text(info.joint_names) + "), found " + names_text(ep.joint_names));
  }
  for (const auto& camera : info.cameras) {
    if (ep.images.find(camera) == ep.images.end()) {
      throw Error(path + ": /observations/images/" + camera +
                  ": expected the camera the bundle's policy needs, found none");
    }
  }
}

/// The recorded step `t` as a robot hands it to the runtime: its readings, the tactile
/// samples since the previous step, the recorded command as the nominal action (none of them
/// for a bundle without joints: `robot` is the bundle's).
runtime::Observation observation_at(const Episode& ep, int64_t t, const std::vector<int64_t>& ends,
                                    const runtime::RuntimeInfo& robot,
                                    std::vector<runtime::CameraImage>& images) {
  runtime::Observation obs;
  obs.time_s = ep.t.empty() ? static_cast<double>(t) / ep.control_rate_hz : ep.t[t];
  if (!robot.joint_names.empty()) {
    obs.qpos = ep.qpos.row(t);
    obs.qvel = ep.qvel.empty() ? nullptr : ep.qvel.row(t);
    obs.num_joints = ep.qpos.dim(1);
  }
  if (robot.action_dim > 0) {
    obs.nominal_action = ep.action.row(t);
    obs.nominal_action_dim = ep.action.dim(1);
  }
  const int64_t first = t == 0 ? 0 : ends[t - 1];
  const int64_t width = ep.tactile.size() / std::max<int64_t>(1, ep.tactile.dim(0));
  obs.tactile = ep.tactile.data.data() + first * width;
  obs.tactile_samples = ends[t] - first;
  images.clear();
  for (const auto& camera : robot.cameras) {
    const NdArray<uint8_t>& frames = ep.images.at(camera);
    images.push_back({frames.row(t), frames.dim(1), frames.dim(2)});
  }
  obs.images = images.data();
  obs.num_images = static_cast<int64_t>(images.size());
  return obs;
}

/// What the replay measured, step by step.
struct ReplayStats {
  std::vector<double> step_ms, perception_ms, policy_ms;
  std::vector<int64_t> steps_in_z = std::vector<int64_t>(kNumAffordances, 0);
  int64_t flagged = 0;
  int64_t safety_limited = 0;        ///< commands the safety limits clamped or held
  int64_t unsafe_plans = 0;          ///< steps whose planned chunk left the limits
  std::vector<double> action_error;  ///< per command entry, |policy - recorded| summed
  int64_t compared = 0;              ///< policy steps in action_error

  void add(const runtime::StepResult& result, const float* recorded, bool learned) {
    if (learned && result.mode == runtime::Mode::kPolicy) {
      action_error.resize(result.action.size(), 0.0);
      for (size_t j = 0; j < result.action.size(); ++j) {
        action_error[j] += std::abs(result.action[j] - recorded[j]);
      }
      ++compared;
    }
    step_ms.push_back(result.latency_ms);
    perception_ms.push_back(result.perception_ms);
    if (result.policy_ms > 0.0) policy_ms.push_back(result.policy_ms);
    ++steps_in_z[static_cast<size_t>(result.z)];
    flagged += result.flags & ~runtime::kWarmingUp ? 1 : 0;
    safety_limited += result.flags & runtime::kSafetyLimited ? 1 : 0;
    unsafe_plans += result.flags & runtime::kUnsafePlan ? 1 : 0;
  }
};

void print_action_error(const ReplayStats& stats, const runtime::RuntimeInfo& info) {
  double sum = 0.0, worst = 0.0;
  size_t worst_joint = 0;
  for (size_t j = 0; j < stats.action_error.size(); ++j) {
    const double mean = stats.action_error[j] / static_cast<double>(stats.compared);
    sum += mean;
    if (mean > worst) {
      worst = mean;
      worst_joint = j;
    }
  }
  std::printf(
      "  policy vs recorded action: mean |error| %.4f (worst joint %s: %.4f) over %lld "
      "policy steps\n",
      sum / static_cast<double>(info.action_dim), info.action_names[worst_joint].c_str(), worst,
      static_cast<long long>(stats.compared));
}

int replay(const Args& args) {
  runtime::RuntimeOptions options;
  options.threads = args.threads;
  std::unique_ptr<runtime::Runtime> rt;
  const runtime::Status loaded = runtime::Runtime::load(args.bundle, options, &rt);
  if (!loaded.ok()) {
    std::fprintf(stderr, "craft_runtime_replay: %s\n", loaded.message.c_str());
    return loaded.code == runtime::StatusCode::kNotImplemented ? 2 : 1;
  }
  const runtime::RuntimeInfo& info = rt->info();
  Episode ep = datasets::read_episode(args.episode);
  check_episode(ep, info, args.episode);
  if (ep.tactile.rank() - 1 != static_cast<int64_t>(info.tactile_sample_shape.size())) {
    ep.tactile = tactile_magnitudes(ep);
  }
  const auto ends = tactile_step_ends(ep);
  std::vector<runtime::CameraImage> images;
  runtime::StepResult result = rt->make_result();
  ReplayStats stats;
  double await_since_s = -1.0;
  runtime::Mode previous_mode = runtime::Mode::kPolicy;
  const bool learned = info.policy != "external";
  std::string trace = trace_header(info.action_dim);
  LoopPacer pacer(ep.control_rate_hz);
  for (int64_t t = 0; t < ep.num_steps(); ++t) {
    if (args.realtime) pacer.wait();
    runtime::Observation obs = observation_at(ep, t, ends, info, images);
    // The operator resets the torque, and for an external recovery the robot's controller
    // reports its recovery done, --reset-after seconds into each.
    if (result.mode != runtime::Mode::kPolicy && t > 0) {
      if (await_since_s < 0.0 || result.mode != previous_mode) await_since_s = obs.time_s;
      const bool waited = obs.time_s - await_since_s >= args.reset_after_s;
      obs.torque_reset = waited && result.mode == runtime::Mode::kAwaitReset;
      obs.recovery_done = waited && result.mode == runtime::Mode::kRecovery;
    } else {
      await_since_s = -1.0;
    }
    previous_mode = result.mode;
    const runtime::Status status = rt->step(obs, &result);
    if (!status.ok()) {
      throw Error(args.episode + ": step " + std::to_string(t) + ": " + status.message);
    }
    stats.add(result, info.action_dim > 0 ? ep.action.row(t) : nullptr, learned);
    if (!args.trace.empty()) trace += trace_row(t, obs.time_s, result);
  }
  if (!args.trace.empty()) write_file_atomic(args.trace, trace);
  const auto report = [](const char* what, const std::vector<double>& ms) {
    if (ms.empty()) return;
    std::printf("  %-22s p50 %7.3f ms   p99 %7.3f ms   max %7.3f ms   (%zu steps)\n", what,
                percentile(ms, 50.0), percentile(ms, 99.0), *std::max_element(ms.begin(), ms.end()),
                ms.size());
  };
  char pacing[64] = "";
  if (args.realtime) std::snprintf(pacing, sizeof pacing, ", paced at %g Hz", ep.control_rate_hz);
  std::printf("%s: %lld steps through %s (estimator %s, policy %s, %d thread%s%s)\n",
              args.episode.c_str(), static_cast<long long>(ep.num_steps()), args.bundle.c_str(),
              info.estimator.c_str(), info.policy.c_str(), args.threads,
              args.threads == 1 ? "" : "s", pacing);
  for (int k = 0; k < kNumAffordances; ++k) {
    std::printf("  z = %-12s %6lld steps\n", info.class_names[static_cast<size_t>(k)].c_str(),
                static_cast<long long>(stats.steps_in_z[static_cast<size_t>(k)]));
  }
  std::printf("  recoveries %lld, flagged steps %lld, deadline misses %lld\n",
              static_cast<long long>(result.recoveries), static_cast<long long>(stats.flagged),
              static_cast<long long>(rt->deadline_misses()));
  std::printf("  safety limits %s: %lld commands limited, %lld unsafe plans\n", info.safety.c_str(),
              static_cast<long long>(stats.safety_limited),
              static_cast<long long>(stats.unsafe_plans));
  if (stats.compared > 0) print_action_error(stats, info);
  report("step()", stats.step_ms);
  report("perception", stats.perception_ms);
  report("policy", stats.policy_ms);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--threads" || a == "--reset-after") && i + 1 < argc) {
      char* end = nullptr;
      const double v = std::strtod(argv[++i], &end);
      if (*end != '\0') return usage(("bad value for " + a).c_str());
      if (a == "--threads") {
        if (v < 1 || v != static_cast<int>(v)) return usage("--threads: expected an integer >= 1");
        args.threads = static_cast<int>(v);
      } else {
        if (v < 0) return usage("--reset-after: expected seconds >= 0");
        args.reset_after_s = v;
      }
    } else if (a == "--trace" && i + 1 < argc) {
      args.trace = argv[++i];
    } else if (a == "--realtime") {
      args.realtime = true;
    } else if (a == "-h" || a == "--help") {
      return usage("replays a recorded episode through the robot runtime");
    } else if (!a.empty() && a[0] == '-') {
      return usage(("unknown option " + a).c_str());
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) return usage("expected BUNDLE and EPISODE");
  args.bundle = positional[0];
  args.episode = positional[1];
  try {
    return replay(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "craft_runtime_replay: error: %s\n", e.what());
    return 1;
  }
}

#include "recorder/record_episode.h"

#include "core/error.h"
#include "core/fs.h"
#include "craft/recorder.h"

namespace craft::recorder {

namespace {

using namespace episode_paths;

void check_recordable(const std::string& path, const Episode& ep) {
  auto problems = validate_episode(ep);
  if (ep.t.empty()) {
    problems.push_back({kTimes, "control-step times (each step is recorded at its time)", "none"});
  }
  if (ep.has_tactile() && ep.tactile_t.empty()) {
    problems.push_back({kTactileTimes, "tactile sample times", "none"});
  }
  if (ep.joint_names.empty()) problems.push_back({kJointNames, "the joints' names", "none"});
  if (!problems.empty()) throw EpisodeError(path, problems);
}

Robot robot_of(const Episode& ep) {
  Robot robot;
  robot.joint_names = ep.joint_names;
  robot.action_names = ep.action_names;
  for (const auto& [name, frames] : ep.images)
    robot.cameras.push_back({name, frames.dim(1), frames.dim(2)});
  return robot;
}

Skin skin_of(const Episode& ep) {
  Skin skin;
  if (!ep.has_tactile()) return skin;
  skin.sensors = ep.tactile.dim(1);
  skin.taxels = ep.tactile.dim(2);
  skin.axes = ep.tactile.rank() == 4 ? ep.tactile.dim(3) : 1;
  skin.names = ep.tactile_names;
  skin.layout_mm = ep.tactile_layout_mm.data;
  skin.rate_hz = ep.tactile_rate_hz;
  return skin;
}

void check(const Status& status, const std::string& temp, const std::string& path) {
  if (status.ok()) return;
  std::string message = status.message;
  for (size_t at = message.find(temp); at != std::string::npos; at = message.find(temp, at)) {
    message.replace(at, temp.size(), path);
  }
  throw Error(message);
}

/// Every stream, step by step: the tactile samples up to the step's time, its frames, the step.
void append_streams(Recorder& recorder, const Episode& ep, const std::string& temp,
                    const std::string& path) {
  const std::vector<int64_t> ends =
      ep.has_tactile() ? tactile_step_ends(ep) : std::vector<int64_t>(ep.num_steps(), 0);
  const int64_t per_sample = ep.has_tactile() ? ep.tactile.size() / ep.tactile.dim(0) : 0;
  int64_t sent = 0;
  auto send_tactile = [&](int64_t end) {
    if (end <= sent) return;
    check(recorder.append_tactile(ep.tactile_t.data() + sent,
                                  ep.tactile.data.data() + sent * per_sample, end - sent),
          temp, path);
    sent = end;
  };
  for (int64_t k = 0; k < ep.num_steps(); ++k) {
    const double t_s = ep.t[static_cast<size_t>(k)];
    send_tactile(ends[static_cast<size_t>(k)]);
    int64_t camera = 0;
    for (const auto& [name, frames] : ep.images) {
      check(recorder.append_frame(camera++, t_s, frames.row(k)), temp, path);
    }
    check(recorder.append_step(t_s, ep.qpos.row(k), ep.qvel.row(k), ep.action.row(k)), temp, path);
  }
  send_tactile(ep.num_tactile_samples());
}

}  // namespace

void record_episode(const std::string& path, const Episode& ep, int image_gzip_level) {
  check_recordable(path, ep);
  RecorderOptions options;
  options.control_rate_hz = ep.control_rate_hz;
  options.task = ep.task;
  options.sim = ep.sim;
  options.torque_condition = ep.torque_condition;
  options.image_gzip_level = image_gzip_level;
  AtomicOutput out(path);
  std::unique_ptr<Recorder> recorder;
  check(Recorder::open(out.temp_path(), robot_of(ep), skin_of(ep), options, &recorder),
        out.temp_path(), path);
  append_streams(*recorder, ep, out.temp_path(), path);
  Closing closing;
  closing.labels = ep.labels;
  closing.labels_source = ep.labels_source;
  if (!ep.outcome.empty()) {
    closing.outcome = ep.outcome == "success" ? Outcome::kSuccess : Outcome::kFailure;
  }
  check(recorder->close(closing), out.temp_path(), path);
  recorder.reset();
  out.commit();
}

}  // namespace craft::recorder

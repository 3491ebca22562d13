#include "rollout/rollout_recording.h"

#include "core/error.h"

namespace craft::rollout {

namespace {

void check(const recorder::Status& status) {
  if (!status.ok()) throw Error(status.message);
}

}  // namespace

RolloutRecording::RolloutRecording(const std::string& path, const Episode& header,
                                   const TactileGeometry& g, const sim::Observation& first) {
  recorder::Robot robot;
  robot.joint_names = header.joint_names;
  for (const auto& [name, image] : first.images) {
    robot.cameras.push_back({name, image.dim(0), image.dim(1)});
    cameras_.push_back(name);
  }
  recorder::Skin skin;
  skin.sensors = g.sensors;
  skin.taxels = g.taxels;
  skin.axes = g.axes;
  skin.names = header.tactile_names;
  skin.layout_mm = header.tactile_layout_mm.data;
  skin.rate_hz = header.tactile_rate_hz;
  tactile_values_ = g.values_per_sample();
  recorder::RecorderOptions options;
  options.control_rate_hz = header.control_rate_hz;
  options.task = header.task;
  options.sim = header.sim;
  options.torque_condition = header.torque_condition;
  check(recorder::Recorder::open(path, robot, skin, options, &recorder_));
}

void RolloutRecording::step(const sim::Observation& obs, const std::vector<float>& action) {
  const auto samples = static_cast<int64_t>(obs.tactile_t.size());
  check(recorder_->append_tactile(obs.tactile_t.data(), obs.tactile.data(), samples));
  for (size_t c = 0; c < cameras_.size(); ++c) {
    const auto image = obs.images.find(cameras_[c]);
    if (image == obs.images.end()) continue;
    check(recorder_->append_frame(static_cast<int64_t>(c), obs.t_s, image->second.data.data()));
  }
  check(recorder_->append_step(obs.t_s, obs.qpos.data(), obs.qvel.data(), action.data()));
}

void RolloutRecording::close(const RolloutTrace& trace) {
  recorder::Closing closing;
  for (const StepTrace& s : trace.steps) closing.labels.push_back(s.label);
  closing.outcome = trace.success ? recorder::Outcome::kSuccess : recorder::Outcome::kFailure;
  check(recorder_->close(closing));
  recorder_.reset();
}

}  // namespace craft::rollout

#pragma once
// A policy config file: {"kind": "policy", "model": ActOptions, "policy": PolicyConfig,
// "data": PolicyDataConfig, "train": the trainer's (train/train_config.h), "compute":
// ComputeConfig}. The same top-level layout as the estimator's, so `craft train` and
// `craft info` read both.

#include <array>
#include <cstdint>
#include <string>

#include "core/config.h"
#include "models/act_options.h"
#include "models/parameter_report.h"

namespace craft::policy {

// The field-table to_json (core/config.h), found by argument-dependent lookup for this
// namespace's structs.
using craft::to_json;

/// PolicyConfig::affordance_input.
enum class AffordanceInput { kProbabilities, kOneHot };
constexpr std::array<EnumName<AffordanceInput>, 2> enum_names(AffordanceInput) {
  return {
      {{AffordanceInput::kProbabilities, "probabilities"}, {AffordanceInput::kOneHot, "one_hot"}}};
}

/// PolicyConfig::action_frame.
enum class ActionFrame { kAbsolute, kRelative };
constexpr std::array<EnumName<ActionFrame>, 2> enum_names(ActionFrame) {
  return {{{ActionFrame::kAbsolute, "absolute"}, {ActionFrame::kRelative, "relative"}}};
}

/// PolicyDataConfig::affordance_from.
enum class AffordanceFrom { kLabels, kEstimator };
constexpr std::array<EnumName<AffordanceFrom>, 2> enum_names(AffordanceFrom) {
  return {{{AffordanceFrom::kLabels, "labels"}, {AffordanceFrom::kEstimator, "estimator"}}};
}

/// Inference settings ("policy"): how select_action() turns chunks into actions.
struct PolicyConfig {
  /// Actions executed from each predicted chunk before the next query (an action queue);
  /// 0 = the whole chunk (model.chunk_size); at most model.chunk_size; 0 or 1 with temporal
  /// ensembling (the model is then queried every step).
  int64_t n_action_steps = 0;
  /// n_action_steps with 0 resolved to `chunk_size`.
  int64_t action_steps(int64_t chunk_size) const {
    return n_action_steps == 0 ? chunk_size : n_action_steps;
  }
  /// ACT's temporal ensembling: query every step, average every chunk's prediction for the
  /// step with weights exp(-m * i), i = 0 for the oldest: m > 0 weighs the older predictions
  /// more, m < 0 the newer ones (LeRobot's ACTTemporalEnsembler takes both).
  bool temporal_ensemble = false;
  /// With an action queue: when this many actions are left, start the next query in the
  /// background with that step's observation, and take its chunk from index prefetch_steps
  /// on, so that each action is executed at the step it was predicted for. The query then has
  /// prefetch_steps control periods to finish instead of stalling the step that empties the
  /// queue (LeRobot's background chunk prefetch). 0 = query when the queue is empty, inside
  /// that step. In [0, n_action_steps), with prefetch_steps + n_action_steps <= chunk_size.
  int64_t prefetch_steps = 0;
  /// With prefetch_steps p: the first query after reset() (an episode's start, or a resume)
  /// also runs in the background, while select_action() holds the pose of that step's qpos
  /// for p steps; its chunk then runs from index 0, p steps late. Without it that query runs
  /// inside its step, which overruns the control period. Meant for poses the robot rests in
  /// (the start, the safe pose), where waiting p periods changes nothing. Needs
  /// model.action_dim == model.qpos_dim.
  bool hold_first_query = false;
  double temporal_ensemble_coeff = 0.01;  ///< m
  /// How the affordance z enters the model at inference: "probabilities" (the estimator's
  /// 3 probabilities) or "one_hot" (of their argmax, as the training labels are).
  AffordanceInput affordance_input = AffordanceInput::kOneHot;
  /// What the network's chunk means: "absolute" joint targets (ACT), or "relative": targets
  /// minus the qpos at the query, a_{t+j} - q_t, so that the regression error scales with the
  /// motion over the chunk rather than with the spread of the poses over the whole dataset
  /// (docs/policy.md, "Action frame"). Needs model.action_dim == model.qpos_dim, same joint order.
  ActionFrame action_frame = ActionFrame::kAbsolute;
  bool relative_actions() const { return action_frame == ActionFrame::kRelative; }
  template <class V>
  void fields(V& v) {
    v("n_action_steps", n_action_steps);
    v("temporal_ensemble", temporal_ensemble);
    v("temporal_ensemble_coeff", temporal_ensemble_coeff);
    v("prefetch_steps", prefetch_steps);
    v("hold_first_query", hold_first_query);
    v("affordance_input", affordance_input);
    v("action_frame", action_frame);
  }
  /// chunk_size, action_dim and qpos_dim of `model` bound these settings.
  void validate(const models::ActOptions& model, const std::string& source = "") const;
};

/// Training data settings ("data").
struct PolicyDataConfig {
  std::string dir;            ///< episode folder (`craft train --data` overrides)
  double val_fraction = 0.2;  ///< episodes held out for validation (ACT: 0.2)
  /// Decoded episodes are kept in memory while their total stays under this many MiB;
  /// the rest are read from disk per sample. 0 = never cache.
  int64_t cache_mb = 4096;
  /// The tactile transform (signals/tactile.h TactileTransformConfig) as JSON; {} = defaults.
  Json tactile = Json::object();
  /// Where the affordance token's z comes from in training (model.affordance_token):
  /// "labels", the episodes' per-step truth, or "estimator", what the trained estimator run
  /// `estimator` confirms at each step after its EMA + duration filter, the z the closed loop
  /// feeds. The filter's lag and errors are then part of what the policy learns from.
  AffordanceFrom affordance_from = AffordanceFrom::kLabels;
  std::string estimator;  ///< estimator run folder (affordance_from "estimator")
  /// Filter settings over the estimator run's own ({"ema_alpha", "duration_ms"}); match the
  /// bundle's `craft export --set online.*`.
  Json estimator_online = Json::object();
  /// Validation passes score at most this many held-out frames, evenly spaced.
  int64_t max_val_samples = 512;
  bool affordance_from_estimator() const { return affordance_from == AffordanceFrom::kEstimator; }
  template <class V>
  void fields(V& v) {
    v("dir", dir);
    v("val_fraction", val_fraction);
    v("cache_mb", cache_mb);
    v("tactile", tactile);
    v("affordance_from", affordance_from);
    v("estimator", estimator);
    v("estimator_online", estimator_online);
    v("max_val_samples", max_val_samples);
  }
  void validate(const std::string& source = "") const;
};

/// Where a policy run's weights start ("init"): fresh, or another run's (fine-tuning, or a warm
/// start across model configs). The optimizer, schedule and step start afresh, and the
/// normalisation statistics are the new run's. A resumed run takes its own last.pt instead.
struct PolicyInitConfig {
  /// A run folder (its last.pt) or a checkpoint file, relative to the working folder; "" =
  /// fresh weights.
  std::string from;
  /// Copy only the tensors whose name and shape match the model's (a config that adds or
  /// drops an input); the rest start fresh, and run.json's init_from lists both.
  bool partial = false;
  template <class V>
  void fields(V& v) {
    v("from", from);
    v("partial", partial);
  }
  void validate(const std::string& source = "") const;
};

struct PolicyRunConfig {
  std::string description;  ///< free text, kept as read
  models::ActOptions model;
  PolicyConfig policy;
  PolicyDataConfig data;
  PolicyInitConfig init;
  ComputeConfig compute;
  /// "kind" is not a field: policy_run_config_from_json checks it and to_json writes it.
  template <class V>
  void fields(V& v) {
    v("description", description);
    v("model", model);
    v("policy", policy);
    v("data", data);
    v("init", init);
    v("compute", compute);
  }
  /// Each part, then what one part demands of another.
  void validate(const std::string& source = "") const;
};

/// Parses and validates a whole policy config but its "train" object (the trainer's); "kind"
/// must be "policy". `source` names the file in messages.
PolicyRunConfig policy_run_config_from_json(const Json& config, const std::string& source = "");
/// The fields with "kind"; "init" only when set.
Json to_json(const PolicyRunConfig& config);

/// {"num_params": trainable count, "modules": {name: count}} of the config's network (built
/// on the CPU with random weights). act_reference.json gives 51,614,095.
models::ParameterReport policy_parameter_report(const Json& config);

}  // namespace craft::policy

#include "export/onnx_export.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cstdlib>

#include "core/fs.h"
#include "core/process.h"
#include "core/text.h"
#include "policy/normalization.h"

namespace craft::exporting {
namespace {

/// Debian's interpreter, which has python3-torch and python3-onnx (the `python3` on a user's
/// PATH may be a virtual environment without them); CRAFT_PYTHON overrides it.
std::string python_interpreter() {
  const char* env = std::getenv("CRAFT_PYTHON");
  return env != nullptr && *env != '\0' ? env : "/usr/bin/python3";
}

/// Tracing ACT at its published size takes about a minute on two cores.
constexpr double kExporterTimeoutS = 1800.0;

/// The exporter's own message (its last line) without its "onnx export: " prefix.
std::string exporter_message(const std::string& output) {
  std::string text = output;
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const size_t line = text.rfind('\n');
  std::string last = line == std::string::npos ? text : text.substr(line + 1);
  const std::string prefix = "onnx export: ";
  if (last.rfind(prefix, 0) == 0) return last.substr(prefix.size());
  return last;
}

/// The probes are the same for every export of the same weights.
constexpr uint64_t kProbeSeed = 20261223;
constexpr int64_t kProbeBatch = 2;

std::vector<int64_t> batched(int64_t batch, std::vector<int64_t> shape) {
  shape.insert(shape.begin(), batch);
  return shape;
}

Json standardized(const char* what, const policy::FeatureStats& stats) {
  return {{"from", what},
          {"compute", "(x - mean) / std, elementwise along the last axis"},
          {"mean", stats.mean},
          {"std", stats.std}};
}

/// The exporter's result file; Error naming it and the field when it is not as written.
std::vector<OnnxModelExport> read_export_results(const std::string& path) {
  const Json result = load_json_file(path);
  std::vector<OnnxModelExport> out;
  try {
    for (const Json& m : result.at("models")) {
      OnnxModelExport e;
      e.name = m.at("name").get<std::string>();
      e.file = m.at("file").get<std::string>();
      e.opset = m.at("opset").get<int>();
      e.inputs = m.at("inputs");
      e.outputs = m.at("outputs");
      e.mirror_max_abs_err = m.at("mirror_max_abs_err").get<double>();
      out.push_back(std::move(e));
    }
  } catch (const Json::exception& e) {
    throw Error(path +
                ": expected the ONNX exporter's result ({\"models\": [{\"name\", "
                "\"file\", \"opset\", \"inputs\", \"outputs\", \"mirror_max_abs_err\"}]}), "
                "found " +
                e.what());
  }
  return out;
}

}  // namespace

OnnxModelRequest estimator_onnx_request(const estimator::EstimatorModelConfig& model,
                                        estimator::EstimatorNet& net, const std::string& weights) {
  torch::NoGradGuard no_grad;
  net.module->eval();
  auto generator = at::detail::createCPUGenerator(kProbeSeed);
  const torch::Tensor x = torch::randn(batched(kProbeBatch, net.sample_shape), generator);
  OnnxModelRequest r;
  r.name = "estimator";
  r.type = enum_name(model.type);
  r.weights = weights;
  const auto& shape = net.sample_shape;
  if (model.uses_scalograms()) {
    r.input_name = "scalograms";
    r.options = {{"in_channels", shape[0]},
                 {"in_height", shape[1]},
                 {"channels", model.channels},
                 {"stem_stride", model.stem_stride},
                 {"num_classes", kNumAffordances}};
  } else {
    r.input_name = "bandpassed";
    r.options = {{"in_channels", shape[0]},
                 {"in_samples", shape[1]},
                 {"hidden", model.hidden},
                 {"num_classes", kNumAffordances}};
  }
  r.probe = {{"input", x}, {"logits", net.forward(x)}};
  return r;
}

OnnxModelRequest policy_onnx_request(policy::ActPolicyModule& module) {
  torch::NoGradGuard no_grad;
  module->eval();
  const models::ActOptions& o = module->model->options;
  auto generator = at::detail::createCPUGenerator(kProbeSeed);
  const auto randn = [&](std::vector<int64_t> shape) {
    return torch::randn(batched(kProbeBatch, std::move(shape)), generator);
  };
  models::ActInputs in;
  OnnxModelRequest r;
  in.qpos = randn({o.qpos_dim});
  r.probe["qpos"] = in.qpos;
  if (o.qvel_dim > 0) r.probe["qvel"] = in.qvel = randn({o.qvel_dim});
  if (o.sa_sensors > 0) {
    r.probe["sa"] = in.sa = randn({o.sa_sensors, o.sa_channels, o.sa_height, o.sa_width});
  }
  if (o.affordance_token) {
    r.probe["affordance"] = in.affordance = randn({models::kAffordanceClasses}).softmax(1);
  }
  if (o.num_cameras() > 0) {
    r.probe["images"] = in.images = randn({o.num_cameras(), 3, o.image_height, o.image_width});
  }
  r.probe["actions"] = module->model->forward(in).actions;
  r.name = "policy";
  r.type = "act";
  r.options = models::to_json(o);
  r.weights_prefix = "model.";
  return r;
}

Json policy_onnx_io(policy::ActPolicyModule& module, const policy::PolicyRunConfig& config) {
  const models::ActOptions& o = module->model->options;
  const policy::NormStats stats = module->normalizer->stats();
  Json inputs = Json::object();
  inputs["qpos"] = standardized("joint angles, rad [qpos_dim]", stats.qpos);
  if (o.qvel_dim > 0)
    inputs["qvel"] = standardized("joint velocities, rad/s [qvel_dim]", stats.qvel);
  if (o.sa_sensors > 0) {
    inputs["sa"] = {{"from", "the runtime's SA pressure images [sa_sensors, H, W] (\"transform\")"},
                    {"compute",
                     "(x[s] - mean[s]) / std[s] per sensor s, then reshaped to [sa_sensors, "
                     "sa_channels, H, W]"},
                    {"mean", stats.sa.mean},
                    {"std", stats.sa.std}};
  }
  if (o.affordance_token) {
    const bool one_hot = config.policy.affordance_input == policy::AffordanceInput::kOneHot;
    inputs["affordance"] = {
        {"from", one_hot ? "the confirmed z after the EMA and the duration filter (the runtime's "
                           "StepResult z: 0 no-contact, 1 success, 2 failure)"
                         : "the EMA-smoothed estimator probabilities [3] (the runtime's "
                           "StepResult z_smoothed)"},
        {"compute", one_hot ? "one-hot [3] of z" : "as they are"}};
  }
  for (int64_t c = 0; c < o.num_cameras(); ++c) {
    inputs["image_" + o.cameras[static_cast<size_t>(c)]] = {
        {"from", "the camera's uint8 RGB frame [H0, W0, 3]"},
        {"crop", models::to_json(o.crop_of(c))},
        {"resize_to", {o.image_height, o.image_width}},
        {"compute",
         "crop is [top, left, bottom, right] as fractions of the frame, resize_to [H, W]. Cut "
         "out the crop: rows round(top * H0) to round(bottom * H0), columns round(left * "
         "W0) to round(right * W0), halves rounded away from zero, clamped to the frame; "
         "resize it to resize_to with OpenCV (INTER_AREA when both sides shrink, INTER_LINEAR "
         "otherwise, none when it has that size); x / 255; (x - mean) / std per channel; HWC "
         "to CHW"},
        {"mean", policy::kImageNetMean},
        {"std", policy::kImageNetStd}};
  }
  const policy::PolicyConfig& pc = config.policy;
  Json output = {
      {"to", "joint targets, rad [B, chunk_size, action_dim]"},
      {"compute", pc.relative_actions()
                      ? "actions * std + mean + qpos, with the raw qpos of the query's own step "
                        "(the action frame is relative)"
                      : "actions * std + mean"},
      {"mean", stats.action.mean},
      {"std", stats.action.std},
      {"schedule",
       pc.temporal_ensemble
           ? "temporal ensembling: a query every step, each step's action the weighted mean of "
             "the chunks that cover it (docs/policy.md)"
           : "a chunk queue: a query every n_action_steps steps, whose actions are executed in "
             "turn, from chunk index prefetch_steps when the query runs ahead in the "
             "background (docs/closed-loop.md)"}};
  return {{"inputs", inputs}, {"outputs", {{"actions", output}}}};
}

std::string estimator_onnx_preprocessing() {
  return "the input is the streaming transform's output (\"transform\"), which the graph "
         "standardises with the trained statistics; softmax the logits, then the EMA and "
         "duration filter (\"filter\"). The runtime runs the estimator only once the transform "
         "holds a full window (not while warming up), and does not update the filter on a step "
         "without tactile samples";
}

Json to_json(const OnnxModelExport& m) {
  return {{"name", m.name},       {"file", m.file},
          {"opset", m.opset},     {"inputs", m.inputs},
          {"outputs", m.outputs}, {"mirror_max_abs_err", m.mirror_max_abs_err}};
}

std::vector<OnnxModelExport> export_onnx_models(const std::vector<OnnxModelRequest>& requests,
                                                const std::string& bundle_dir,
                                                const std::string& work_dir) {
  make_dirs(work_dir);
  Json models = Json::array();
  for (const OnnxModelRequest& r : requests) {
    const std::string probe = work_dir + "/probe_" + r.name + ".pt";
    models::save_named_tensors(probe, r.probe);
    models.push_back({{"name", r.name},
                      {"type", r.type},
                      {"options", r.options},
                      {"weights", r.weights},
                      {"weights_prefix", r.weights_prefix},
                      {"input_name", r.input_name},
                      {"probe", probe},
                      {"out", bundle_dir + "/" + r.name + ".onnx"}});
  }
  const std::string spec = work_dir + "/onnx_spec.json";
  const std::string result_path = work_dir + "/onnx_result.json";
  write_json_atomic(
      spec, {{"opset", kOnnxOpset}, {"tolerance", kOnnxMirrorTolerance}, {"models", models}});
  const std::string script = data_path("python/craft/onnx_export.py");
  const ProcessResult run = run_process(
      {python_interpreter(), script, "--spec", spec, "--result", result_path}, kExporterTimeoutS);
  if (run.timed_out) {
    throw Error("ONNX export: " + script + " did not finish within " +
                format_duration(kExporterTimeoutS));
  }
  if (run.exit_code != 0) {
    if (run.signal != 0) {
      throw Error("ONNX export: " + script + " was ended by signal " + std::to_string(run.signal) +
                  " (out of memory?): " + exporter_message(run.output));
    }
    const bool missing_module = run.output.find("ModuleNotFoundError") != std::string::npos;
    const std::string message = exporter_message(run.output);
    throw Error("ONNX export: " +
                (message.empty() ? python_interpreter() + " " + script + " exited " +
                                       std::to_string(run.exit_code) + " without a message"
                                 : message) +
                (missing_module ? " (the export runs " + python_interpreter() +
                                      " with python3-torch and python3-onnx: "
                                      "scripts/install_deps.sh installs them)"
                                : ""));
  }
  return read_export_results(result_path);
}

}  // namespace craft::exporting

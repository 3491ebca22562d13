#pragma once
// `craft export --onnx`: the bundle's networks as ONNX files (docs/export.md). The graphs are
// traced from the PyTorch mirror of each network (python/craft/torch_nets.py) by
// python/craft/onnx_export.py under Debian's python3-torch; the weights come from the C++
// checkpoint, and the mirror must first reproduce the C++ forward on a probe.

#include <string>
#include <vector>

#include "core/config.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_model.h"
#include "export/export.h"
#include "models/state_dict.h"
#include "policy/act_policy.h"
#include "policy/policy_config.h"

namespace craft::exporting {

/// ONNX opset of the exported graphs (torch 1.13's newest; 13 is the least the issue allows).
inline constexpr int kOnnxOpset = 17;
/// Largest max-abs difference between the mirror and the C++ forward that an export accepts.
inline constexpr double kOnnxMirrorTolerance = 1e-4;

/// One network to export.
struct OnnxModelRequest {
  std::string name;            ///< "estimator" or "policy": the file is <name>.onnx
  std::string type;            ///< "cwt_cnn", "seq_mlp" or "act"
  Json options;                ///< the mirror's sizes (torch_nets.py's constructor arguments)
  std::string weights;         ///< a named-tensor file of the C++ module
  std::string weights_prefix;  ///< the network's part of `weights` ("model." of a policy)
  std::string input_name;      ///< the estimator's input ("scalograms" or "bandpassed")
  /// Inputs by ONNX name (the policy's "images" [B, N, 3, H, W] is split per camera) and the
  /// C++ forward's output on them ("logits" or "actions").
  models::NamedTensors probe;
};

/// The estimator's request: its mirror's sizes and a probe of `net`'s forward (eval mode) on
/// seeded random inputs [2, sample_shape...]. `weights` is the file that holds net's state.
OnnxModelRequest estimator_onnx_request(const estimator::EstimatorModelConfig& model,
                                        estimator::EstimatorNet& net, const std::string& weights);
/// The policy's request: ACT's sizes and a probe of module->model's forward with latent 0; the
/// caller sets `weights` once the bundle's policy/weights.pt is written.
OnnxModelRequest policy_onnx_request(policy::ActPolicyModule& module);

/// What a caller of the policy's ONNX graph does outside it: per input the normalization
/// (with its mean and std), the image crop and resize; for the output the unnormalization and
/// the action frame. Written into the manifest beside the file.
Json policy_onnx_io(policy::ActPolicyModule& module, const policy::PolicyRunConfig& config);

/// What a caller of the estimator's ONNX graph does outside it (the manifest's
/// "preprocessing").
std::string estimator_onnx_preprocessing();

/// Writes <bundle_dir>/<name>.onnx for each request, using `work_dir` for the probe and spec
/// files. Error naming the model, and the module and operation ONNX cannot express, when the
/// export is refused; or saying what to install when python3-torch or python3-onnx is missing.
std::vector<OnnxModelExport> export_onnx_models(const std::vector<OnnxModelRequest>& requests,
                                                const std::string& bundle_dir,
                                                const std::string& work_dir);

}  // namespace craft::exporting

// craft export: a trained estimator (+ policy) as a bundle for the robot runtime.

#include <iostream>

#include "cli.h"
#include "core/text.h"
#include "export/export.h"

namespace craft::cli {

void register_export(CLI::App& root, CommandTable& table) {
  auto options = std::make_shared<exporting::ExportOptions>();
  auto no_recovery = std::make_shared<bool>(false);
  auto config = std::make_shared<std::string>();
  auto onnx = std::make_shared<bool>(false);
  auto onnx_only = std::make_shared<bool>(false);
  CLI::App* app = root.add_subcommand(
      "export", "Export a trained estimator and a policy as a bundle for the robot runtime");
  app->add_option("--estimator", options->estimator_run, "estimator run folder (craft train)")
      ->required();
  app->add_option("--policy", options->policy,
                  "'scripted' (an external controller: yours, or the simulator's scripted "
                  "expert in craft rollout) or a policy run folder");
  app->add_option("--recovery", options->recovery_file,
                  "a recovery trajectory JSON (craft recovery), or 'external' for your "
                  "controller's own (default: recovery.json of the training data folder, else "
                  "external)");
  app->add_option("--robot", options->robot_file,
                  "a robot file with each action entry's safety limits (default: the training "
                  "data's range with a margin, --set safety.*)");
  app->add_flag("--perception-only", options->perception_only,
                "a bundle without joints: step() takes no qpos and returns no command "
                "(perception and the mode switch for your own controller)");
  app->add_option("--checkpoint", options->checkpoint, "estimator checkpoint (default: best.pt)");
  app->add_option("--policy-checkpoint", options->policy_checkpoint,
                  "policy checkpoint (default: best.pt of the policy run)");
  app->add_option("--tactile-rate-hz", options->tactile_rate_hz,
                  "the robot's tactile rate (0 = the training data's)")
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--no-recovery", *no_recovery,
                "bundle with the recovery switch off (failures are only reported)");
  app->add_option("--set", options->overrides,
                  "change an inference setting in the bundled configs: key=value, key one of " +
                      join(exporting::kExportOverridableKeys) + " (repeatable)");
  app->add_option("--config", *config,
                  "an export config (configs/fig3/export_*.json): the recovery switch and the "
                  "inference settings; --no-recovery and --set override it");
  app->add_flag("--onnx", *onnx,
                "also write estimator.onnx and policy.onnx, checked against the C++ forward "
                "(docs/export.md)");
  app->add_flag("--onnx-only", *onnx_only,
                "write the ONNX files without the libtorch weights (for ONNX Runtime or "
                "TensorRT; the C++ runtime cannot run such a bundle)")
      ->excludes(app->get_option("--onnx"));
  app->add_option("--out", options->out_dir, "bundle folder to create")->required();
  table.add(app, [options, no_recovery, config, onnx, onnx_only]() {
    if (*no_recovery) options->recovery_enabled = false;
    if (*onnx) options->onnx = exporting::OnnxMode::kAlso;
    if (*onnx_only) options->onnx = exporting::OnnxMode::kOnly;
    const exporting::ExportOptions o =
        config->empty()
            ? *options
            : exporting::with_export_config(*options, exporting::load_export_config(*config));
    const exporting::ExportResult bundle = exporting::export_bundle(o);
    if (!bundle.recovery_note.empty()) {
      std::cerr << "craft export: " << bundle.recovery_note << "\n";
    }
    std::cout << "bundle " << bundle.bundle_dir << ": estimator " << bundle.estimator_type << " ("
              << bundle.estimator_params << " params), policy " << bundle.policy_type << ", "
              << bundle.files.size() << " files checksummed in manifest.json\n";
    std::cout << "  robot " << bundle.robot.text() << "\n  recovery " << bundle.recovery
              << ", safety limits "
              << (bundle.safety_source.empty() ? std::string("off")
                                               : "from " + bundle.safety_source)
              << "\n";
    for (const exporting::OnnxModelExport& m : bundle.onnx) {
      std::cout << "  " << m.file << ": opset " << m.opset << ", traced from the PyTorch mirror ("
                << "max |mirror - C++| " << number_text(m.mirror_max_abs_err) << " on the probe)\n";
    }
    return 0;
  });
}

}  // namespace craft::cli

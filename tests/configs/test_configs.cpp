// The configs shipped in configs/ and configs/fig3/, the only tests that read them: every one
// parses and validates, the model configs have the paper's sizes, and configs/fig3/ is the
// recipe docs/results.md reports (the plant, the crops, the action frame, the z source and the
// stages' warm starts).

#include <gtest/gtest.h>

#include <string>

#include "core/config.h"
#include "estimator/estimator_config.h"
#include "estimator/estimator_input.h"
#include "estimator/estimator_model.h"
#include "export/export.h"
#include "policy/policy_config.h"
#include "sim/sim_config.h"
#include "test_util.h"
#include "train/estimator_run.h"
#include "train/train_config.h"

namespace craft {
namespace {

const std::string kConfigs = std::string(CRAFT_SOURCE_DIR) + "/configs/";

train::PolicyTrainingConfig fig3_policy(const std::string& name) {
  const std::string path = kConfigs + "fig3/" + name;
  return train::policy_training_config_from_json(load_json_file(path), path);
}

TEST(PolicyConfigs, ParseAndActReferenceHasActsParameterCount) {
  const std::string dir = kConfigs;
  for (const char* name :
       {"act.json", "cact_sa.json", "cact_sa_ra.json", "act_reference.json", "act_cpu.json",
        "cact_sa_cpu.json", "cact_sa_ra_cpu.json", "fig3/act.json", "fig3/cact_sa.json",
        "fig3/cact_sa_ra_first.json", "fig3/cact_sa_ra.json"}) {
    SCOPED_TRACE(name);
    const Json config = load_config(dir + name, {});
    const train::PolicyTrainingConfig run = train::policy_training_config_from_json(config, name);
    const Json again = train::to_json(run);
    EXPECT_EQ(train::to_json(train::policy_training_config_from_json(again, name)), again);
  }
  const models::ParameterReport report =
      policy::policy_parameter_report(load_config(dir + "act_reference.json", {}));
  EXPECT_EQ(report.num_params, 51614095);
  EXPECT_EQ(report.modules.at("backbone"), 11166912);
  EXPECT_EQ(report.modules.at("transformer"), 22718592);
  EXPECT_EQ(report.modules.at("encoder"), 17332736);
}

// The configs a user starts from fit any robot: its joints, commands and cameras come from the
// data. The Fig. 3 recipe names the simulator's (its crops name cameras).
TEST(PolicyConfigs, TheShippedConfigsLeaveTheRobotToTheData) {
  for (const char* name : {"act.json", "act_cpu.json", "cact_sa.json", "cact_sa_cpu.json",
                           "cact_sa_ra.json", "cact_sa_ra_cpu.json"}) {
    SCOPED_TRACE(name);
    const train::PolicyTrainingConfig run =
        train::policy_training_config_from_json(load_config(kConfigs + name, {}), name);
    EXPECT_TRUE(run.model.every_camera());
    EXPECT_EQ(run.model.qpos_dim, models::kFromData);
    EXPECT_EQ(run.model.action_dim, models::kFromData);
    EXPECT_NE(run.model.qvel_dim, 16);
  }
}

TEST(CliInfo, CountsAConfigLeftToTheDataOnTheData) {
  test::TempDir dir;
  const std::string data = test::write_episodes(dir.file("data"), 2, 20, true);
  const std::string config = kConfigs + "cact_sa_cpu.json";
  const auto without = test::run_craft("info --config " + config);
  EXPECT_EQ(without.exit_code, 1);
  EXPECT_NE(without.err.find("model.qpos_dim, model.qvel_dim, model.action_dim, model.sa_sensors, "
                             "model.cameras: expected counts and camera names"),
            std::string::npos)
      << without.err;
  EXPECT_NE(without.err.find("--data DIR"), std::string::npos) << without.err;
  const auto on_data = test::run_craft("info --config " + config + " --data " + data);
  ASSERT_EQ(on_data.exit_code, 0) << on_data.err;
  const auto named =
      test::run_craft("info --config " + config +
                      " --set model.qpos_dim=16 --set model.qvel_dim=16 --set model.action_dim=16"
                      " --set model.sa_sensors=2 --set 'model.cameras=[\"global\"]'");
  ASSERT_EQ(named.exit_code, 0) << named.err;
  EXPECT_EQ(Json::parse(on_data.out)["num_params"], Json::parse(named.out)["num_params"]);
}

TEST(SkinConfigs, SimulateTheirSkinsAndTheEstimatorsFitThem) {
  const std::string dir = kConfigs + "skins/";
  const struct {
    const char* name;
    std::vector<int64_t> shape;
    double rate_hz;
  } skins[] = {{"anyskin", {1, 5, 3}, 400.0}, {"xela", {2, 16, 3}, 1000.0}};
  const std::map<std::string, std::string> sims = {{"anyskin", "sim_anyskin_1x5x3_400hz.json"},
                                                   {"xela", "sim_xela_2x16x3_1khz.json"}};
  for (const auto& skin : skins) {
    SCOPED_TRACE(skin.name);
    const sim::SimConfig sim = sim::load_sim_config(dir + sims.at(skin.name));
    const TactileGeometry geometry = sim::sim_tactile_geometry(sim.tactile);
    EXPECT_EQ(geometry.sample_shape(), skin.shape);
    EXPECT_EQ(sim.tactile.rate_hz, skin.rate_hz);
    // Everything else is the default plant.
    sim::SimConfig plant = sim;
    plant.tactile = sim::SimConfig{}.tactile;
    EXPECT_EQ(sim::to_json(plant),
              sim::to_json(sim::load_sim_config(kConfigs + "sim_unscrew.json")));
    for (const char* features : {"magnitude", "axes"}) {
      const std::string path = dir + "estimator_" + skin.name + "_" + features + ".json";
      const train::EstimatorTrainingConfig c =
          train::estimator_training_config_from_json(load_json_file(path), path);
      EXPECT_EQ(enum_name(c.signals.ra_source), std::string(features));
      const auto shape = estimator::estimator_sample_shape(c.signals, skin.rate_hz, geometry,
                                                           estimator::EstimatorInput::kScalograms,
                                                           path);  // cwt_cnn
      const int64_t groups = std::string(features) == "axes" ? 3 * skin.shape[0] : skin.shape[0];
      EXPECT_EQ(shape, (std::vector<int64_t>{groups * 2 * 4, 32, 16}));
    }
  }
}

// configs/unfastening: a nutrunner's torque (1 x 1) sampled by angle, whose cycles run at 53 to
// 376 Hz in one data set. Both estimators take every one of those rates with one input shape.
TEST(EstimatorConfigs, TheUnfasteningConfigsFitEveryRateOfTheToolWithOneShape) {
  TactileGeometry torque;
  torque.sensors = 1;
  torque.taxels = 1;
  for (const char* name : {"estimator_cwt_cnn.json", "estimator_seq_mlp.json"}) {
    SCOPED_TRACE(name);
    const std::string path = kConfigs + "unfastening/" + name;
    const train::EstimatorTrainingConfig c =
        train::estimator_training_config_from_json(load_json_file(path), path);
    const estimator::EstimatorInput input = estimator::estimator_input_for(c.model);
    const auto shape = estimator::estimator_sample_shape(c.signals, 53.5, torque, input, path);
    for (const double rate_hz : {54.0, 96.0, 109.0, 376.5}) {
      EXPECT_EQ(estimator::estimator_sample_shape(c.signals, rate_hz, torque, input, path), shape)
          << rate_hz;
    }
    EXPECT_EQ(c.data.classes.size(), 2u);  // cycles engage within the history: no no-contact
  }
}

TEST(EstimatorConfigs, HaveThePaperSizes) {
  const std::string dir = kConfigs;
  const train::EstimatorParameterReport cnn =
      train::estimator_parameter_report(load_json_file(dir + "estimator_cwt_cnn.json"));
  EXPECT_NEAR(static_cast<double>(cnn.parameters.num_params), 245e3, 24.5e3) << to_json(cnn).dump();
  EXPECT_EQ(cnn.input_shape, (std::vector<int64_t>{16, 32, 16}));
  int64_t sum = 0;
  for (const auto& [name, count] : cnn.parameters.modules) sum += count;
  EXPECT_EQ(sum, cnn.parameters.num_params);
  const train::EstimatorParameterReport mlp =
      train::estimator_parameter_report(load_json_file(dir + "estimator_seq_mlp.json"));
  EXPECT_NEAR(static_cast<double>(mlp.parameters.num_params), 2.1e6, 0.21e6) << to_json(mlp).dump();
  EXPECT_EQ(mlp.input_shape, (std::vector<int64_t>{4, 1024}));
  EXPECT_EQ(to_json(mlp).at("model"), "seq_mlp");
}

TEST(SimConfigs, LoadWithThePublishedPlant) {
  const sim::SimConfig c = sim::load_sim_config(kConfigs + "sim_unscrew.json");
  EXPECT_EQ(c.substeps(), 20);
  EXPECT_EQ(c.image_height, 120);
  EXPECT_EQ(c.image_width, 160);
  // The simulator's defaults are the plant the published results were measured on.
  EXPECT_TRUE(c.screw_recess);
  EXPECT_TRUE(c.firm_grip);
  EXPECT_EQ(sim::to_json(c), sim::to_json(sim::SimConfig{}));
}

TEST(CliInfo, ReportsTheShippedModelsParameterCounts) {
  const std::string& configs = kConfigs;
  const auto act = test::run_craft("info --config " + configs + "act_reference.json");
  ASSERT_EQ(act.exit_code, 0) << act.err;
  EXPECT_EQ(Json::parse(act.out)["num_params"], 51614095);
  const auto cnn = test::run_craft("info --config " + configs + "estimator_cwt_cnn.json");
  ASSERT_EQ(cnn.exit_code, 0) << cnn.err;
  const int64_t cnn_params = Json::parse(cnn.out)["num_params"];
  EXPECT_NEAR(cnn_params, 245000, 24500);
  const auto mlp = test::run_craft("info --config " + configs + "estimator_seq_mlp.json");
  ASSERT_EQ(mlp.exit_code, 0) << mlp.err;
  EXPECT_NEAR(Json::parse(mlp.out)["num_params"].get<int64_t>(), 2100000, 210000);
}

TEST(Fig3Configs, ThePlantIsTheDefaultWithTheFixtureAndDemonstrationSettings) {
  const sim::SimConfig rollouts = sim::load_sim_config(kConfigs + "fig3/rollouts.json");
  sim::SimConfig expected;
  expected.screw_jitter_mm = 1.0;
  expected.demonstrations.perturbation_mm = 2.0;
  expected.demonstrations.retry = true;
  EXPECT_EQ(sim::to_json(rollouts), sim::to_json(expected));
  const sim::SimConfig demos = sim::load_sim_config(kConfigs + "fig3/demonstrations.json");
  expected.demonstrations.drive_perturbation_mm = 0.5;
  expected.demonstrations.grasp_settle_s = 0.3;
  EXPECT_EQ(sim::to_json(demos), sim::to_json(expected));
  // The same demonstrations with the expert's seat losses (issue 31).
  const sim::SimConfig losses =
      sim::load_sim_config(kConfigs + "fig3/demonstrations_seat_losses.json");
  expected.seat_loss.probability = 0.3;
  EXPECT_EQ(sim::to_json(losses), sim::to_json(expected));
}

TEST(SkatingConfigs, TheDefaultPlantWithTheExpertsSeatLosses) {
  sim::SimConfig expected;
  expected.seat_loss.probability = 0.3;
  EXPECT_EQ(sim::to_json(sim::load_sim_config(kConfigs + "skating/sim_demonstrations.json")),
            sim::to_json(expected));
  expected.seat_loss.probability = 1.0;
  EXPECT_EQ(sim::to_json(sim::load_sim_config(kConfigs + "skating/sim_rollouts.json")),
            sim::to_json(expected));
}

TEST(Fig3Configs, EachPolicyCarriesItsCropsActionFrameAndZSource) {
  const train::PolicyTrainingConfig act = fig3_policy("act.json");
  EXPECT_TRUE(act.policy.relative_actions());
  EXPECT_EQ(act.model.image_crops.size(), 2u);
  EXPECT_EQ(act.model.image_crops.count("global"), 1u);
  EXPECT_EQ(act.model.image_crops.count("left_wrist"), 1u);
  EXPECT_EQ(act.train.base.steps, 12000);
  EXPECT_TRUE(act.init.from.empty());

  const train::PolicyTrainingConfig first = fig3_policy("cact_sa_ra_first.json");
  const train::PolicyTrainingConfig sa_ra = fig3_policy("cact_sa_ra.json");
  for (const auto* c : {&first, &sa_ra}) {
    EXPECT_TRUE(c->policy.relative_actions());
    EXPECT_TRUE(c->model.affordance_token);
    EXPECT_TRUE(c->data.affordance_from_estimator());
    EXPECT_EQ(c->data.estimator, "runs/estimator");
    EXPECT_EQ(c->data.estimator_online.at("duration_ms"), 400);
    EXPECT_EQ(c->model.image_crops.count("left_wrist") + c->model.image_crops.count("right_wrist"),
              2u);
  }
  EXPECT_EQ(first.train.base.steps, 8000);
  EXPECT_TRUE(first.init.from.empty());
  EXPECT_EQ(sa_ra.train.base.steps, 3000);
  EXPECT_DOUBLE_EQ(sa_ra.train.base.lr, 0.5 * first.train.base.lr);
  EXPECT_EQ(sa_ra.init.from, "runs/cact_sa_ra_first");
  EXPECT_FALSE(sa_ra.init.partial);

  const train::PolicyTrainingConfig sa = fig3_policy("cact_sa.json");
  EXPECT_FALSE(sa.model.affordance_token);
  EXPECT_EQ(sa.model.sa_sensors, 2);
  EXPECT_EQ(sa.init.from, "runs/cact_sa_ra");
  EXPECT_TRUE(sa.init.partial);
  EXPECT_EQ(sa.model.image_crops.size(), 2u);
}

TEST(Fig3Configs, BundlesFilterAsTheirPolicyLearnedAndQueueWithAPrefetch) {
  // A config object's keys come in sorted order.
  const std::vector<std::string> queue = {"policy.n_action_steps=25", "policy.prefetch_steps=5",
                                          "policy.temporal_ensemble=false"};
  for (const char* variant : {"act", "cact_sa"}) {
    SCOPED_TRACE(variant);
    const auto config =
        exporting::load_export_config(kConfigs + "fig3/export_" + variant + ".json");
    EXPECT_FALSE(config.recovery_enabled);
    EXPECT_EQ(config.overrides(), queue);
  }
  const auto config = exporting::load_export_config(kConfigs + "fig3/export_cact_sa_ra.json");
  EXPECT_TRUE(config.recovery_enabled);
  std::vector<std::string> expected = {"online.duration_ms=400"};
  expected.insert(expected.end(), queue.begin(), queue.end());
  EXPECT_EQ(config.overrides(), expected);
  // The filter the policy learned its z from is the bundle's.
  EXPECT_EQ("online.duration_ms=" +
                fig3_policy("cact_sa_ra.json").data.estimator_online.at("duration_ms").dump(),
            config.overrides().front());
}

TEST(Fig3Configs, TheEstimatorIsTheShippedCwtCnn) {
  const std::string path = kConfigs + "fig3/estimator.json";
  const train::EstimatorTrainingConfig fig3 =
      train::estimator_training_config_from_json(load_json_file(path), path);
  const std::string shipped_path = kConfigs + "estimator_cwt_cnn.json";
  train::EstimatorTrainingConfig shipped =
      train::estimator_training_config_from_json(load_json_file(shipped_path), shipped_path);
  shipped.description = fig3.description;
  EXPECT_EQ(to_json(fig3), to_json(shipped));
}

}  // namespace
}  // namespace craft

// The trainer's "train" object and the whole run configs over it: the model's part is read by
// the layer that runs the model, which leaves "train" to the trainer.

#include <gtest/gtest.h>

#include <string>

#include "core/config.h"
#include "estimator/estimator_config.h"
#include "policy/policy_config.h"
#include "train/train_config.h"

namespace craft::train {
namespace {

/// The message of the Error that parsing `train` (from cfg.json) throws; "" when none.
std::string train_error(const Json& train) {
  try {
    trainer_config_from_json(train, "cfg.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TrainConfig, ValidateNamesFieldAndValue) {
  EXPECT_EQ(train_error(Json::parse(R"({"batch_size": 0})")),
            "cfg.json: train.batch_size: expected > 0, found 0");
  EXPECT_EQ(train_error(Json::parse(R"({"steps": 0})")),
            "cfg.json: train.steps: expected > 0 (or train.epochs > 0), found 0");
}

// The trainer's own keys share the "train" object with TrainConfig's, in one field table.
TEST(TrainerConfig, RoundTripsAndRefusesUnknownKeys) {
  const Json j = Json::parse(R"({"steps": 5, "schedule": "constant", "warmup_steps": 2})");
  const TrainerConfig c = trainer_config_from_json(j, "cfg.json");
  EXPECT_EQ(c.base.steps, 5);
  EXPECT_EQ(c.schedule, LrSchedule::kConstant);
  EXPECT_EQ(c.warmup_steps, 2);
  const Json written = to_json(c);
  EXPECT_EQ(written.at("schedule"), "constant");
  EXPECT_EQ(written.size(), 12u);
  EXPECT_EQ(to_json(trainer_config_from_json(written, "cfg.json")), written);
  const std::string what = train_error(Json{{"schedul", "cosine"}});
  EXPECT_NE(what.find("did you mean 'schedule'"), std::string::npos) << what;
  EXPECT_EQ(train_error(Json{{"schedule", "linear"}}),
            "cfg.json: train.schedule: expected \"constant\" or \"cosine\", found \"linear\"");
}

TEST(TrainingConfig, TheEstimatorPartLeavesTrainToTheTrainer) {
  const Json file = {{"kind", "estimator"},
                     {"train", {{"steps", 7}, {"lr", 0.01}}},
                     {"online", {{"duration_ms", 200.0}}}};
  const estimator::EstimatorConfig model_part =
      estimator::estimator_config_from_json(file, "e.json");
  EXPECT_DOUBLE_EQ(model_part.online.duration_ms, 200.0);
  EXPECT_EQ(estimator::to_json(model_part).count("train"), 0u);

  const EstimatorTrainingConfig both = estimator_training_config_from_json(file, "e.json");
  EXPECT_EQ(both.train.base.steps, 7);
  EXPECT_DOUBLE_EQ(both.train.base.lr, 0.01);
  EXPECT_DOUBLE_EQ(both.online.duration_ms, 200.0);
  const Json written = to_json(both);
  EXPECT_EQ(written.at("train").at("steps"), 7);
  EXPECT_EQ(to_json(estimator_training_config_from_json(written, "e.json")), written);

  // Without "train", the trainer's defaults; a bad key in it is the trainer's error.
  EXPECT_EQ(estimator_training_config_from_json({{"kind", "estimator"}}, "e.json").train.base.steps,
            TrainConfig{}.steps);
  try {
    estimator_training_config_from_json({{"kind", "estimator"}, {"train", {{"stpes", 1}}}},
                                        "e.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("e.json: unknown key 'train.stpes'"), std::string::npos)
        << e.what();
  }
}

TEST(TrainingConfig, ThePolicyPartLeavesTrainToTheTrainer) {
  const Json file = {{"kind", "policy"}, {"train", {{"steps", 9}, {"batch_size", 4}}}};
  EXPECT_EQ(policy::to_json(policy::policy_run_config_from_json(file, "p.json")).count("train"),
            0u);
  const PolicyTrainingConfig both = policy_training_config_from_json(file, "p.json");
  EXPECT_EQ(both.train.base.steps, 9);
  EXPECT_EQ(both.train.base.batch_size, 4);
  EXPECT_EQ(to_json(both).at("train").at("batch_size"), 4);
  EXPECT_EQ(to_json(both).at("kind"), "policy");
}

}  // namespace
}  // namespace craft::train

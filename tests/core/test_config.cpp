#include <gtest/gtest.h>

#include <fstream>

#include "core/config.h"
#include "test_util.h"

namespace craft {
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

TEST(JsonFields, ReadsTypedFieldsAndKeepsDefaults) {
  const Json j = Json::parse(R"({"steps": 12, "lr": 0.5, "seed": 7})");
  TrainConfig c = parse_fields<TrainConfig>(JsonFields(j, "train", "cfg.json"));
  EXPECT_EQ(c.steps, 12);
  EXPECT_DOUBLE_EQ(c.lr, 0.5);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.batch_size, TrainConfig{}.batch_size);
}

TEST(JsonFields, UnknownKeyIsNamedWithSuggestion) {
  const std::string what = train_error(Json::parse(R"({"stpes": 12})"));
  EXPECT_NE(what.find("cfg.json"), std::string::npos) << what;
  EXPECT_NE(what.find("unknown key 'train.stpes'"), std::string::npos) << what;
  EXPECT_NE(what.find("did you mean 'steps'"), std::string::npos) << what;
}

TEST(JsonFields, WrongTypeNamesPathExpectedAndFound) {
  EXPECT_EQ(train_error(Json::parse(R"({"steps": "many"})")),
            "cfg.json: train.steps: expected an integer, found \"many\"");
}

TEST(JsonFields, UnsignedAcceptsNonNegativeIntegersBuiltInCode) {
  TrainConfig c = parse_fields<TrainConfig>(JsonFields(Json{{"seed", 3}}, "train"));
  EXPECT_EQ(c.seed, 3u);
  EXPECT_THROW(parse_fields<TrainConfig>(JsonFields(Json{{"seed", -3}}, "train")), Error);
}

TEST(JsonFields, NonObjectIsRefused) {
  EXPECT_THROW(JsonFields(Json::parse("[1, 2]"), "train", "x.json"), Error);
}

TEST(TrainConfig, ValidateNamesFieldAndValue) {
  EXPECT_EQ(train_error(Json::parse(R"({"batch_size": 0})")),
            "cfg.json: train.batch_size: expected > 0, found 0");
}

TEST(TrainConfig, RoundTripsThroughJson) {
  TrainConfig c;
  c.steps = 99;
  c.lr = 3e-4;
  c.seed = 42;
  const TrainConfig back = parse_fields<TrainConfig>(JsonFields(to_json(c), "train"));
  EXPECT_EQ(back.steps, 99);
  EXPECT_DOUBLE_EQ(back.lr, 3e-4);
  EXPECT_EQ(back.seed, 42u);
}

TEST(ComputeConfig, RefusesUnknownDevice) {
  const Json j = Json::parse(R"({"device": "tpu"})");
  try {
    parse_fields<ComputeConfig>(JsonFields(j, "compute", "c.json"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "c.json: compute.device: expected one of cpu, cuda, auto, found 'tpu'");
  }
}

TEST(Overrides, SetsNestedValuesWithJsonTypes) {
  Json j = Json::parse(R"({"train": {"steps": 10}})");
  apply_overrides(j, {"train.steps=25", "train.lr=1e-4", "model.type=cwt_cnn", "train.flag=true",
                      "model.sizes=[1,2]"});
  EXPECT_EQ(j["train"]["steps"], 25);
  EXPECT_DOUBLE_EQ(j["train"]["lr"].get<double>(), 1e-4);
  EXPECT_EQ(j["model"]["type"], "cwt_cnn");
  EXPECT_EQ(j["train"]["flag"], true);
  EXPECT_EQ(j["model"]["sizes"], Json::parse("[1,2]"));
}

TEST(Overrides, MalformedAssignmentsAreUsageErrors) {
  Json j = Json::parse(R"({"train": 5})");
  EXPECT_THROW(apply_override(j, "train.steps"), UsageError);
  EXPECT_THROW(apply_override(j, "=3"), UsageError);
  EXPECT_THROW(apply_override(j, "train..x=3"), UsageError);
  // Valid JSON that no double holds: nlohmann's out_of_range, not a parse error.
  EXPECT_THROW(apply_override(j, "lr=1e999"), UsageError);
  // The library names its field and the entry; the CLI turns "overrides" into --set.
  try {
    apply_override(j, "train.steps=3");
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_EQ(e.field(), "overrides");
    EXPECT_EQ(e.entry(), "train.steps=3");
    EXPECT_EQ(std::string(e.what()), "overrides train.steps=3: 'train' is not an object");
  }
}

TEST(Overrides, UnknownKeyFromSetIsCaughtByTheParser) {
  Json j = Json::object();
  apply_override(j, "train.log_evry=5");
  try {
    parse_fields<TrainConfig>(JsonFields(j["train"], "train", "overrides"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'log_every'"), std::string::npos);
  }
}

// One field table drives both directions: what to_json writes parses back to the same config,
// and the trainer's own keys share the "train" object with TrainConfig's.
TEST(FieldTable, TrainerConfigRoundTripsAndRefusesUnknownKeys) {
  const Json j = Json::parse(R"({"steps": 5, "schedule": "constant", "warmup_steps": 2})");
  const TrainerConfig c = trainer_config_from_json(j, "cfg.json");
  EXPECT_EQ(c.base.steps, 5);
  EXPECT_EQ(c.schedule, LrSchedule::kConstant);
  const Json written = to_json(c);
  EXPECT_EQ(written.at("schedule"), "constant");
  EXPECT_EQ(written.size(), 12u);
  EXPECT_EQ(to_json(trainer_config_from_json(written, "cfg.json")), written);
  const std::string what = train_error(Json{{"schedul", "cosine"}});
  EXPECT_NE(what.find("did you mean 'schedule'"), std::string::npos) << what;
}

TEST(FieldTable, EnumErrorListsTheValidNames) {
  EXPECT_EQ(train_error(Json{{"schedule", "linear"}}),
            "cfg.json: train.schedule: expected \"constant\" or \"cosine\", found \"linear\"");
  EXPECT_EQ(expected_names({"a", "b", "c"}), "one of \"a\", \"b\", \"c\"");
  EXPECT_STREQ(enum_name(LrSchedule::kCosine), "cosine");
}

TEST(LoadConfig, ReportsSyntaxErrorsWithTheFile) {
  test::TempDir dir;
  const std::string path = dir.file("bad.json");
  std::ofstream(path) << "{\"train\": {\"steps\": 3,}}";
  try {
    load_config(path, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": invalid JSON"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_config(dir.file("missing.json"), {}), Error);
}

TEST(LoadConfig, AppliesOverridesOnTopOfTheFile) {
  test::TempDir dir;
  const std::string path = dir.file("ok.json");
  std::ofstream(path) << R"({"train": {"steps": 3}})";
  const Json j = load_config(path, {"train.steps=9"});
  EXPECT_EQ(j["train"]["steps"], 9);
}

}  // namespace
}  // namespace craft

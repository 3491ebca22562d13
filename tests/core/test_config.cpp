#include <gtest/gtest.h>

#include <array>
#include <fstream>

#include "core/config.h"
#include "test_util.h"

namespace craft {
namespace {

/// A config of the shape every config has: defaults, one field table, validate(), a mode.
enum class Shape { kFlat, kRamp };
constexpr std::array<EnumName<Shape>, 2> enum_names(Shape) {
  return {{{Shape::kFlat, "flat"}, {Shape::kRamp, "ramp"}}};
}
struct LoopConfig {
  int64_t steps = 1000;
  int64_t batch_size = 32;
  double lr = 1e-3;
  uint64_t seed = 0;
  Shape shape = Shape::kRamp;
  template <class V>
  void fields(V& v) {
    v("steps", steps);
    v("batch_size", batch_size);
    v("lr", lr);
    v("seed", seed);
    v("shape", shape);
  }
  void validate(const std::string& source = "") const {
    if (batch_size <= 0) {
      config_value_error(source, "loop.batch_size", "> 0", std::to_string(batch_size));
    }
  }
};

LoopConfig parse_loop(const Json& loop, const std::string& source = "cfg.json") {
  return parse_fields<LoopConfig>(JsonFields(loop, "loop", source));
}

/// The message of the Error that parsing `loop` (from cfg.json) throws; "" when none.
std::string loop_error(const Json& loop) {
  try {
    parse_loop(loop);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(JsonFields, ReadsTypedFieldsAndKeepsDefaults) {
  const LoopConfig c = parse_loop(Json::parse(R"({"steps": 12, "lr": 0.5, "seed": 7})"));
  EXPECT_EQ(c.steps, 12);
  EXPECT_DOUBLE_EQ(c.lr, 0.5);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.batch_size, LoopConfig{}.batch_size);
}

TEST(JsonFields, UnknownKeyIsNamedWithSuggestion) {
  const std::string what = loop_error(Json::parse(R"({"stpes": 12})"));
  EXPECT_NE(what.find("cfg.json"), std::string::npos) << what;
  EXPECT_NE(what.find("unknown key 'loop.stpes'"), std::string::npos) << what;
  EXPECT_NE(what.find("did you mean 'steps'"), std::string::npos) << what;
}

TEST(JsonFields, WrongTypeNamesPathExpectedAndFound) {
  EXPECT_EQ(loop_error(Json::parse(R"({"steps": "many"})")),
            "cfg.json: loop.steps: expected an integer, found \"many\"");
}

TEST(JsonFields, UnsignedAcceptsNonNegativeIntegersBuiltInCode) {
  EXPECT_EQ(parse_loop(Json{{"seed", 3}}).seed, 3u);
  EXPECT_THROW(parse_loop(Json{{"seed", -3}}), Error);
}

TEST(JsonFields, NonObjectIsRefused) {
  EXPECT_THROW(JsonFields(Json::parse("[1, 2]"), "train", "x.json"), Error);
}

TEST(FieldTable, ValidateNamesFieldAndValue) {
  EXPECT_EQ(loop_error(Json::parse(R"({"batch_size": 0})")),
            "cfg.json: loop.batch_size: expected > 0, found 0");
}

// One field table drives both directions: what to_json writes parses back to the same config.
TEST(FieldTable, RoundTripsThroughJson) {
  LoopConfig c;
  c.steps = 99;
  c.lr = 3e-4;
  c.seed = 42;
  c.shape = Shape::kFlat;
  const Json written = to_json(c);
  EXPECT_EQ(written.at("shape"), "flat");
  EXPECT_EQ(written.size(), 5u);
  const LoopConfig back = parse_loop(written);
  EXPECT_EQ(back.steps, 99);
  EXPECT_DOUBLE_EQ(back.lr, 3e-4);
  EXPECT_EQ(back.seed, 42u);
  EXPECT_EQ(to_json(back), written);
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
  apply_override(j, "loop.bach_size=5");
  try {
    parse_loop(j["loop"], "overrides");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'batch_size'"), std::string::npos);
  }
}

TEST(FieldTable, EnumErrorListsTheValidNames) {
  EXPECT_EQ(loop_error(Json{{"shape", "linear"}}),
            "cfg.json: loop.shape: expected \"flat\" or \"ramp\", found \"linear\"");
  EXPECT_EQ(expected_names({"a", "b", "c"}), "one of \"a\", \"b\", \"c\"");
  EXPECT_STREQ(enum_name(Shape::kRamp), "ramp");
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

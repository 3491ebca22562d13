// A sweep file is read through its field table: each variant an object of its own, named by
// its index in messages, with its config path made relative to the sweep file.

#include <gtest/gtest.h>

#include <string>

#include "core/fs.h"
#include "test_util.h"
#include "train/sweep.h"

namespace craft {
namespace {

TEST(SweepConfig, VariantsParseItemByItemAndResolveTheirConfigs) {
  const test::TempDir dir("sweep-config");
  write_file_atomic(dir.file("s.json"), R"({"seeds": [4],
    "variants": [{"name": "a", "config": "a.json", "set": ["train.steps=2"]},
                 {"name": "b", "config": "/abs/b.json"}]})");
  const train::SweepConfig c = train::load_sweep_config(dir.file("s.json"));
  ASSERT_EQ(c.variants.size(), 2u);
  EXPECT_EQ(c.variants[0].config, dir.file("a.json"));
  EXPECT_EQ(c.variants[0].set, std::vector<std::string>{"train.steps=2"});
  EXPECT_EQ(c.variants[1].config, "/abs/b.json");
  EXPECT_EQ(c.seeds, std::vector<int64_t>{4});
  const Json written = to_json(c);
  EXPECT_EQ(written.at("variants").size(), 2u);
  EXPECT_EQ(written.at("variants")[1].at("name"), "b");
}

TEST(SweepConfig, RefusesBadVariantsNamingTheItem) {
  const test::TempDir dir("sweep-config");
  const auto refused = [&](const std::string& text, const std::vector<std::string>& fragments) {
    write_file_atomic(dir.file("s.json"), text);
    test::expect_error([&] { train::load_sweep_config(dir.file("s.json")); }, fragments);
  };
  refused(R"({"variants": [{"name": "a", "config": "a.json"}, {"name": "b"}]})",
          {dir.file("s.json") + ": variants[1].config: expected a config file path"});
  refused(R"({"variants": [{"nme": "a", "config": "a.json"}]})",
          {"variants[0]", "nme", "did you mean 'name'"});
  refused(R"({"variants": {"name": "a"}})", {"variants: expected a list of objects"});
  refused(R"({"variants": []})", {"variants: expected at least one variant"});
  refused(R"({"variants": [{"name": "a", "config": "x"}, {"name": "a", "config": "y"}]})",
          {"variants[1].name: expected unique names", "'a' twice"});
  refused(R"({"variants": [{"name": "a/b", "config": "x"}]})",
          {"variants[0].name: expected a non-empty name without '/'"});
}

}  // namespace
}  // namespace craft

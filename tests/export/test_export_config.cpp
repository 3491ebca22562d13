// `craft export --config`: an export config file is read through its field table and merged
// under the options the flags set; a bad one is refused naming the file and the key.

#include <gtest/gtest.h>

#include <string>

#include "core/fs.h"
#include "export/export.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

TEST(ExportConfig, SettingsBecomeTheOverridesTheFlagsWouldGive) {
  const test::TempDir dir("export-config");
  write_file_atomic(dir.file("e.json"), R"({"kind": "export", "description": "x",
    "recovery_enabled": false, "online": {"duration_ms": 400, "ema_alpha": 0.5},
    "policy": {"n_action_steps": 25, "temporal_ensemble": false}})");
  const exporting::ExportConfig config = exporting::load_export_config(dir.file("e.json"));
  EXPECT_EQ(config.description, "x");
  EXPECT_EQ(config.overrides(), (std::vector<std::string>{
                                    "online.duration_ms=400", "online.ema_alpha=0.5",
                                    "policy.n_action_steps=25", "policy.temporal_ensemble=false"}));
  // An option's own override of a key replaces the file's; the file's switch turns recovery off.
  exporting::ExportOptions options;
  options.overrides = {"online.ema_alpha=0.2"};
  const exporting::ExportOptions merged = exporting::with_export_config(options, config);
  EXPECT_FALSE(merged.recovery_enabled);
  EXPECT_EQ(merged.overrides,
            (std::vector<std::string>{"online.duration_ms=400", "policy.n_action_steps=25",
                                      "policy.temporal_ensemble=false", "online.ema_alpha=0.2"}));
  // Recovery stays off when the options turned it off, whatever the file says.
  exporting::ExportConfig on = config;
  on.recovery_enabled = true;
  options.recovery_enabled = false;
  EXPECT_FALSE(exporting::with_export_config(options, on).recovery_enabled);
  options.recovery_enabled = true;
  EXPECT_TRUE(exporting::with_export_config(options, on).recovery_enabled);
}

TEST(ExportConfig, RefusesTrainingSettingsUnknownFieldsAndOtherKinds) {
  const test::TempDir dir("export-config");
  auto refused = [&](const std::string& text, const std::vector<std::string>& fragments) {
    write_file_atomic(dir.file("e.json"), text);
    test::expect_error([&] { exporting::load_export_config(dir.file("e.json")); }, fragments);
  };
  refused(R"({"kind": "export", "policy": {"chunk_size": 10}})",
          {dir.file("e.json") + ": policy.chunk_size: expected one of online.ema_alpha",
           "found an unknown key"});
  refused(R"({"kind": "export", "online": {"duration": 10}})",
          {"online.duration: expected", "did you mean 'online.duration_ms'"});
  refused(R"({"kind": "export", "recovery": false})",
          {dir.file("e.json"), "recovery", "recovery_enabled"});
  refused(R"({"kind": "policy"})", {dir.file("e.json") + ": kind: expected \"export\""});
  refused(R"({"kind": "export", "online": 3})", {"online: expected an object, found 3"});
}

}  // namespace
}  // namespace craft::runtime

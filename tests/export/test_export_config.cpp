// `craft export --config`: an export config file is read into the options the flags set, and a
// bad one is refused naming the file and the key.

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
  ExportOptions options;
  options.overrides = {"online.ema_alpha=0.2"};
  read_export_config(dir.file("e.json"), options);
  EXPECT_FALSE(options.recovery_enabled);
  EXPECT_EQ(options.overrides,
            (std::vector<std::string>{"online.ema_alpha=0.2", "online.duration_ms=400",
                                      "online.ema_alpha=0.5", "policy.n_action_steps=25",
                                      "policy.temporal_ensemble=false"}));
}

TEST(ExportConfig, RefusesTrainingSettingsUnknownFieldsAndOtherKinds) {
  const test::TempDir dir("export-config");
  auto refused = [&](const std::string& text, const std::vector<std::string>& fragments) {
    write_file_atomic(dir.file("e.json"), text);
    test::expect_error(
        [&] {
          ExportOptions options;
          read_export_config(dir.file("e.json"), options);
        },
        fragments);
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

// The shipped model configs against the independent PyTorch reference
// (tests/reference/act_reference.py, Debian's python3-torch): the same parameter counts, module
// by module, at ACT's published size and at the CPU size of the Fig. 3 policies (the Fig. 3
// recipe, whose robot is named: the configs of configs/ leave it to the data).

#include <gtest/gtest.h>

#include <string>

#include "core/config.h"
#include "policy/policy_config.h"
#include "test_util.h"

namespace craft {
namespace {

TEST(ConfigsPython, ParameterCountsAgreeWithThePythonReference) {
  CRAFT_REQUIRE_PYTHON("numpy torch");
  const std::string configs = std::string(CRAFT_SOURCE_DIR) + "/configs/";
  const std::string script = std::string(CRAFT_SOURCE_DIR) + "/tests/reference/act_reference.py";
  for (const char* name : {"act_reference.json", "fig3/cact_sa_ra.json"}) {
    SCOPED_TRACE(name);
    const Json report = to_json(policy::policy_parameter_report(load_config(configs + name, {})));
    const auto r = test::run_command(std::string(CRAFT_TEST_PYTHON) + " " + script +
                                     " count --config " + configs + name);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    const std::string& out = r.out;
    const Json py = Json::parse(out.substr(out.find('{')));
    EXPECT_EQ(report.at("num_params"), py.at("num_params"));
    EXPECT_EQ(report.at("modules"), py.at("modules"));
  }
}

}  // namespace
}  // namespace craft

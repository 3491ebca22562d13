#pragma once
// The paper's Fig. 3 as a picture: task success per policy, one bar per torque condition (and
// recovery setting), read from `craft rollout` summaries.

#include <cstdint>
#include <string>
#include <vector>

namespace craft::rollout {

struct SuccessBar {
  std::string group;  ///< the policy ("ACT", "CACT(SA)", ...)
  std::string
      series;  ///< the condition ("sufficient torque", "insufficient torque, no recovery", ...)
  double success_rate = 0.0;
  int64_t rollouts = 0;
};

/// One bar per "LABEL=DIR/summary.json" spec, in order: group LABEL, series the summary's torque
/// (with ", no recovery" when recovery was off). Specs with the same LABEL and series (seed
/// sets of one policy) pool into one bar over all their rollouts. Error naming the file and
/// field when a summary lacks "torque", "success_rate" or "num_rollouts"; OptionError on
/// `summary` for a spec without '='.
std::vector<SuccessBar> success_bars_from_summaries(const std::vector<std::string>& specs);

/// Grouped bar chart with percentages and rollout counts above the bars; PNG, written atomically.
/// OptionError on `summary` when there are no bars.
void render_success_chart(const std::vector<SuccessBar>& bars, const std::string& title,
                          const std::string& path);

}  // namespace craft::rollout

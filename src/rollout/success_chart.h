#pragma once
// The paper's Fig. 3 as a picture: task success per policy, one bar per torque condition (and
// recovery setting), read from `craft rollout` summaries; and the same kind of chart of how the
// estimator agreed with the plant's truth in those rollouts (summary.json's "perception").

#include <cstdint>
#include <string>
#include <vector>

namespace craft::rollout {

/// One bar: a share drawn as a percentage, over `rollouts` rollouts.
struct ChartBar {
  std::string group;   ///< the policy ("ACT", "CACT(SA)", ...)
  std::string series;  ///< the condition ("sufficient torque", ...) or the measure
  double fraction = 0.0;
  int64_t rollouts = 0;
};

/// One bar per "LABEL=DIR/summary.json" spec, in order: group LABEL, series the summary's torque
/// (with ", no recovery" when recovery was off). Specs with the same LABEL and series (seed
/// sets of one policy) pool into one bar over all their rollouts. Error naming the file and
/// field when a summary lacks "torque", "success_rate" or "num_rollouts"; OptionError on
/// `summary` for a spec without '='.
std::vector<ChartBar> success_bars_from_summaries(const std::vector<std::string>& specs);

/// Per "LABEL=DIR/summary.json" spec, bars of the estimator against the plant's truth: group
/// "LABEL, <torque> torque", series the confirmed z's accuracy, the raw argmax's accuracy, the
/// confirmed z's failure recall (when the truth had failure steps) and the share of time z was
/// confirmed failure while the truth was not. Specs with the same group pool their step counts.
/// Error naming the file and field when a summary lacks "perception".
std::vector<ChartBar> perception_bars_from_summaries(const std::vector<std::string>& specs);

/// Grouped bar chart with percentages and rollout counts above the bars, `y_label` over the
/// axis; PNG, written atomically. OptionError on `summary` when there are no bars.
void render_bar_chart(const std::vector<ChartBar>& bars, const std::string& title,
                      const std::string& y_label, const std::string& path);

}  // namespace craft::rollout

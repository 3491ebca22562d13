// craft chart: the Fig. 3 bar chart of task success from `craft rollout --bundle` summaries, or
// (--perception) of how the estimator agreed with the plant's truth in them.

#include <cstdio>

#include "cli.h"
#include "core/text.h"
#include "rollout/success_chart.h"

namespace craft::cli {

void register_chart(CLI::App& root, CommandTable& table) {
  struct Args {
    std::vector<std::string> summaries;
    std::string title = "Task success in the simulator";
    std::string out;
    bool perception = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "chart", "Bar chart of task success (the paper's Fig. 3) from rollout summaries");
  app->add_option("--summary", args->summaries,
                  "LABEL=DIR/summary.json of a `craft rollout --bundle` run (repeatable; bars "
                  "are grouped by LABEL, coloured by torque)")
      ->required();
  app->add_option("--title", args->title, "chart title");
  app->add_flag("--perception", args->perception,
                "chart the estimator against the plant's truth (summary.json's \"perception\": "
                "z accuracy, raw argmax accuracy, failure recall, false failure time) instead");
  app->add_option("--out", args->out, "PNG to write")->required();
  table.add(app, [args]() {
    const auto bars = args->perception ? rollout::perception_bars_from_summaries(args->summaries)
                                       : rollout::success_bars_from_summaries(args->summaries);
    const std::string title = args->perception && args->title == Args().title
                                  ? "The estimator against the plant's truth, in closed loop"
                                  : args->title;
    rollout::render_bar_chart(bars, title, args->perception ? "share" : "task success", args->out);
    for (const auto& b : bars) {
      std::printf("%-16s %-34s %6s of %lld\n", b.group.c_str(), b.series.c_str(),
                  percent_text(b.fraction).c_str(), static_cast<long long>(b.rollouts));
    }
    std::printf("%s\n", args->out.c_str());
    return 0;
  });
}

}  // namespace craft::cli

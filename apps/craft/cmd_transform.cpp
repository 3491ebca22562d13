// craft transform --episode FILE --out DIR [--step T] [--config FILE] [--set k=v]: pictures and
// exact tensors of an episode's mechanoreceptor transform (SA maps, RA scalograms, timeline).

#include <cstdio>
#include <memory>

#include "cli.h"
#include "core/config.h"
#include "datasets/episode.h"
#include "signals/tactile.h"
#include "viz/transform_render.h"

namespace craft::cli {

void register_transform(CLI::App& root, CommandTable& table) {
  struct Args {
    std::string episode, out, config;
    int64_t step = -1;
    std::vector<std::string> overrides;
  };
  auto a = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand(
      "transform",
      "Render SA maps, RA1/RA2 scalograms and a timeline of an episode (PNG), and "
      "write the exact per-step tensors (.npy)");
  app->add_option("--episode", a->episode, "an episode file (.hdf5) with tactile data")->required();
  app->add_option("--out", a->out, "output folder (created)")->required();
  app->add_option("--step", a->step,
                  "control step to render; -1 = the step with the most RA1 vibration energy");
  app->add_option("--config", a->config,
                  "JSON config; its \"tactile\" object sets the transform (docs/signals.md)");
  app->add_option("--set", a->overrides, "override a config key, e.g. --set tactile.num_scales=32");
  table.add(app, [a, &table]() {
    const Json config = load_config(a->config, a->overrides);
    JsonFields root(config, "", a->config);
    const signals::TactileTransformConfig tactile =
        parse_fields<signals::TactileTransformConfig>(root.object("tactile"));
    datasets::EpisodeReadOptions read;
    read.images = false;
    const Episode episode = datasets::read_episode(a->episode, read);
    const auto report = viz::render_transform(episode, tactile, a->out, a->step, a->episode);
    if (!table.globals().quiet) {
      std::printf("craft transform: step %lld of %s\n", static_cast<long long>(report.step),
                  a->episode.c_str());
      for (const auto& file : report.files) std::printf("  %s\n", file.c_str());
    }
    return 0;
  });
}

}  // namespace craft::cli

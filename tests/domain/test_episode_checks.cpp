// The domain terms (domain/episode.h), in memory, with no file in between: the affordance's
// names, an episode's checks and the tactile samples each control step owns.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "domain/episode.h"
#include "test_util.h"

namespace craft {
namespace {

TEST(Affordance, NamesFollowTheLabels) {
  EXPECT_EQ(affordance_names(), (std::vector<std::string>{"no-contact", "success", "failure"}));
  for (int label = 0; label < kNumAffordances; ++label) {
    EXPECT_EQ(affordance_name(label), affordance_names()[label]);
  }
  EXPECT_STREQ(affordance_name(7), "unknown");
}

TEST(ValidateEpisode, AValidEpisodeHasNoProblem) {
  EXPECT_TRUE(validate_episode(test::make_episode(20, 1000.0, true)).empty());
}

TEST(ValidateEpisode, NamesTheObjectTheExpectationAndTheFinding) {
  Episode ep = test::make_episode(20, 1000.0, false);
  ep.action = NdArray<float>({19, 16});
  ep.labels[3] = 9;
  ep.qvel.data[5] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<EpisodeProblem> problems = validate_episode(ep);
  std::vector<std::string> text;
  for (const EpisodeProblem& p : problems) text.push_back(format_problem("ep.hdf5", p));
  const std::string all = ::testing::PrintToString(text);
  EXPECT_NE(all.find("ep.hdf5: /action: expected 20 steps (as /observations/qpos), found 19 steps"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("ep.hdf5: /labels/affordance: expected labels 0 (no-contact), 1 (success) "
                     "or 2 (failure), found 9 at [3]"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("ep.hdf5: /observations/qvel: expected finite values, found nan at [0, 5]"),
            std::string::npos)
      << all;
}

TEST(ValidateEpisode, SkipsTheObjectsAReaderFoundBroken) {
  Episode ep = test::make_episode(20, 1000.0, false);
  ep.action = NdArray<float>({19, 16});
  ASSERT_FALSE(validate_episode(ep).empty());
  EXPECT_TRUE(validate_episode(ep, {episode_paths::kAction}).empty());
}

TEST(EpisodeError, ListsEveryProblemOfTheFile) {
  const EpisodeError error(
      "ep.hdf5", {{"/action", "float32 [T, A]", "int8"}, {"attribute sim", "a bool", "2"}});
  EXPECT_EQ(std::string(error.what()),
            "ep.hdf5: 2 problems in the episode file\n"
            "  ep.hdf5: /action: expected float32 [T, A], found int8\n"
            "  ep.hdf5: attribute sim: expected a bool, found 2");
  EXPECT_EQ(error.problems().size(), 2u);
}

TEST(TactileStepEnds, ByRateOrByTimestamps) {
  Episode ep = test::make_episode(4, 1000.0, false);
  EXPECT_EQ(tactile_step_ends(ep), (std::vector<int64_t>{20, 40, 60, 80}));
  // With timestamps a step owns the samples up to its own time: here a late first packet.
  ep.t = {0.0, 0.02, 0.04, 0.06};
  for (int64_t i = 0; i < 80; ++i) ep.tactile_t.push_back(0.005 + 0.001 * static_cast<double>(i));
  EXPECT_EQ(tactile_step_ends(ep), (std::vector<int64_t>{0, 16, 36, 56}));
}

}  // namespace
}  // namespace craft

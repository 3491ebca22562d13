#include <gtest/gtest.h>

#include "core/text.h"

namespace craft {
namespace {

TEST(Text, EditDistance) {
  EXPECT_EQ(edit_distance("", ""), 0);
  EXPECT_EQ(edit_distance("steps", "stpes"), 2);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
}

TEST(Text, ClosestMatchIgnoresFarCandidates) {
  EXPECT_EQ(closest_match("log_evry", {"log_every", "lr", "steps"}), "log_every");
  EXPECT_EQ(closest_match("zzzzzzzz", {"log_every", "lr"}), "");
}

TEST(Text, SplitAndJoin) {
  EXPECT_EQ(split("a.b..c", '.'), (std::vector<std::string>{"a", "b", "", "c"}));
  EXPECT_EQ(join({"x", "y"}), "x, y");
}

TEST(Text, FormatDuration) {
  EXPECT_EQ(format_duration(0.25), "250 ms");
  EXPECT_EQ(format_duration(12.34), "12.3 s");
  EXPECT_EQ(format_duration(245), "4 min 05 s");
  EXPECT_EQ(format_duration(3720), "1 h 02 min");
}

}  // namespace
}  // namespace craft

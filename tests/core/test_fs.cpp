#include <gtest/gtest.h>

#include <filesystem>

#include "core/fs.h"
#include "test_util.h"

namespace craft {
namespace {

int count_files(const std::string& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicOutput, CommitReplacesTheDestination) {
  test::TempDir dir;
  const std::string path = dir.file("a.json");
  write_file_atomic(path, "old");
  write_json_atomic(path, Json{{"x", 1}});
  EXPECT_EQ(Json::parse(read_file(path))["x"], 1);
  EXPECT_EQ(count_files(dir.path()), 1);
}

TEST(AtomicOutput, AbandonedOutputLeavesNoFile) {
  test::TempDir dir;
  const std::string path = dir.file("b.bin");
  {
    AtomicOutput out(path);
    write_file_atomic(out.temp_path(), "partial");
    EXPECT_TRUE(path_exists(out.temp_path()));
  }
  EXPECT_FALSE(path_exists(path));
  EXPECT_EQ(count_files(dir.path()), 0);
}

TEST(AtomicOutput, MissingFolderIsAnError) {
  test::TempDir dir;
  EXPECT_THROW(write_file_atomic(dir.file("no/such/dir/x"), "x"), Error);
}

TEST(LinkFileAtomic, LaterWritesOfEitherNameLeaveTheOtherAsItWas) {
  test::TempDir dir;
  write_file_atomic(dir.file("last"), "step 6");
  write_file_atomic(dir.file("best"), "step 2");
  link_file_atomic(dir.file("last"), dir.file("best"));
  EXPECT_EQ(read_file(dir.file("best")), "step 6");
  EXPECT_TRUE(std::filesystem::equivalent(dir.file("best"), dir.file("last")));
  write_file_atomic(dir.file("last"), "step 12");
  EXPECT_EQ(read_file(dir.file("best")), "step 6");
  EXPECT_EQ(count_files(dir.path()), 2);
  EXPECT_THROW(link_file_atomic(dir.file("none"), dir.file("best")), Error);
  EXPECT_EQ(read_file(dir.file("best")), "step 6");
}

TEST(MakeDirs, CreatesParents) {
  test::TempDir dir;
  make_dirs(dir.file("a/b/c"));
  EXPECT_TRUE(is_directory(dir.file("a/b/c")));
}

}  // namespace
}  // namespace craft

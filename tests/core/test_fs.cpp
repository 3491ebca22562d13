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

TEST(MakeDirs, CreatesParents) {
  test::TempDir dir;
  make_dirs(dir.file("a/b/c"));
  EXPECT_TRUE(is_directory(dir.file("a/b/c")));
}

}  // namespace
}  // namespace craft

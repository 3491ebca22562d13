// The fuzz harnesses (fuzz/) on every seed of their corpus and every crash input kept as a
// regression: each must run to its end, as it did when the crash was fixed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz_util.h"

namespace craft::fuzz {

int fuzz_episode(const uint8_t* data, size_t size);
int fuzz_episode_file(const uint8_t* data, size_t size);
int fuzz_npy(const uint8_t* data, size_t size);
int fuzz_config(const uint8_t* data, size_t size);
int fuzz_bundle(const uint8_t* data, size_t size);
int fuzz_runtime_step(const uint8_t* data, size_t size);

namespace {

namespace fs = std::filesystem;

struct Harness {
  const char* name;
  int (*run)(const uint8_t* data, size_t size);
};

const Harness kHarnesses[] = {
    {"fuzz_episode", fuzz_episode}, {"fuzz_episode_file", fuzz_episode_file},
    {"fuzz_npy", fuzz_npy},         {"fuzz_config", fuzz_config},
    {"fuzz_bundle", fuzz_bundle},   {"fuzz_runtime_step", fuzz_runtime_step}};

/// The files of `dir`, sorted; none when it does not exist.
std::vector<std::string> inputs_in(const std::string& dir) {
  std::vector<std::string> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

class FuzzReplay : public ::testing::TestWithParam<Harness> {};

void replay(const Harness& harness, const std::vector<std::string>& files) {
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const std::string bytes = read_whole_file(file);
    EXPECT_EQ(harness.run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), 0);
  }
}

TEST_P(FuzzReplay, EverySeedRuns) {
  const auto seeds = inputs_in(std::string(CRAFT_SOURCE_DIR) + "/fuzz/corpus/" + GetParam().name);
  ASSERT_FALSE(seeds.empty()) << "no seeds for " << GetParam().name
                              << " (scripts/fuzz_corpus.py makes them)";
  replay(GetParam(), seeds);
}

TEST_P(FuzzReplay, EveryKeptCrashRuns) {
  replay(GetParam(),
         inputs_in(std::string(CRAFT_SOURCE_DIR) + "/tests/fuzz_regressions/" + GetParam().name));
}

INSTANTIATE_TEST_SUITE_P(Harnesses, FuzzReplay, ::testing::ValuesIn(kHarnesses),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace craft::fuzz

// Named-tensor files: a round trip, and pickles whose tensors reach past their storage, which
// must be refused with the file and the tensor named instead of read out of bounds.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <fstream>
#include <iterator>
#include <string>

#include "core/error.h"
#include "models/state_dict.h"
#include "test_util.h"

namespace craft {
namespace {

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

class StateDictFile : public ::testing::Test {
 protected:
  /// Saves {"w": a [3] float tensor} and replaces the first `from` in the pickle by `to`
  /// (the same length: the archive's directory stays valid and libtorch checks no CRC).
  std::string saved_with(const std::string& from, const std::string& to) {
    const std::string path = dir_.file("w.pt");
    models::save_named_tensors(path, {{"w", torch::arange(3, torch::kFloat)}});
    std::string bytes = read_bytes(path);
    const size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos) << "the pickle changed its layout";
    if (at != std::string::npos) bytes.replace(at, from.size(), to);
    write_bytes(path, bytes);
    return path;
  }

  std::string refusal(const std::string& path) {
    try {
      models::load_named_tensors(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  test::TempDir dir_{"state_dict"};
};

// The pickle's opcodes (torch::pickle_save's): the storage tuple ends BININT1 3 (its
// elements), TUPLE; then BININT1 0 (the offset), MARK BININT1 3 TUPLE (the sizes), MARK
// BININT1 1 TUPLE (the strides).
const std::string kStorageElements("K\x03t", 3);
const std::string kOffsetSizes("K\x00(K\x03t", 6);
const std::string kStrides("(K\x01t", 4);

TEST(StateDict, RoundTripsNamedTensors) {
  test::TempDir dir("state_dict");
  const auto w = torch::randn({2, 3});
  models::save_named_tensors(dir.file("w.pt"), {{"a.w", w}, {"b", torch::arange(4)}});
  const models::NamedTensors back = models::load_named_tensors(dir.file("w.pt"));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(torch::equal(back.at("a.w"), w));
  EXPECT_TRUE(torch::equal(back.at("b"), torch::arange(4)));
}

TEST_F(StateDictFile, UnchangedPickleLoads) {
  const std::string path = saved_with(kOffsetSizes, kOffsetSizes);
  EXPECT_TRUE(torch::equal(models::load_named_tensors(path).at("w"), torch::arange(3.0)));
}

TEST_F(StateDictFile, RefusesSizesPastTheStorage) {
  const std::string msg = refusal(saved_with(kOffsetSizes, std::string("K\x00(K\x7ft", 6)));
  EXPECT_NE(msg.find("w.pt: w: expected a tensor within its storage, found shape [127] at "
                     "offset 0 past its storage of 12 bytes"),
            std::string::npos)
      << msg;
}

TEST_F(StateDictFile, RefusesAnOffsetPastTheStorage) {
  const std::string msg = refusal(saved_with(kOffsetSizes, std::string("K\x7f(K\x03t", 6)));
  EXPECT_NE(msg.find("found shape [3] at offset 127 past its storage of 12 bytes"),
            std::string::npos)
      << msg;
}

TEST_F(StateDictFile, RefusesStridesPastTheStorage) {
  const std::string msg = refusal(saved_with(kStrides, std::string("(K\x7ft", 4)));
  EXPECT_NE(msg.find("w.pt: w: expected a tensor within its storage"), std::string::npos) << msg;
}

TEST_F(StateDictFile, RefusesAnEmptyStorage) {
  const std::string msg = refusal(saved_with(kStorageElements, std::string("K\x00t", 3)));
  EXPECT_NE(msg.find("past its storage of 0 bytes"), std::string::npos) << msg;
}

}  // namespace
}  // namespace craft

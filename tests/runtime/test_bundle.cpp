#include <gtest/gtest.h>

#include <fstream>

#include "core/fs.h"
#include "runtime/bundle.h"
#include "runtime/manifest.h"
#include "test_util.h"

namespace craft::runtime {
namespace {

using test::TempDir;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Sha256, MatchesKnownVectorsAndCoreutils) {
  EXPECT_EQ(sha256_bytes(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_bytes("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  TempDir dir;
  std::string bytes(200000, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 31 + 7);
  write_file_atomic(dir.file("w.bin"), bytes);
  const auto r = test::run_command("sha256sum " + dir.file("w.bin"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.substr(0, 64), sha256_file(dir.file("w.bin")));
}

class Bundle : public ::testing::Test {
 protected:
  void SetUp() override {
    write_file_atomic(dir_.file("weights.pt"), "pretend weights");
    write_file_atomic(dir_.file("recovery.json"), "{}");
    BundleManifest manifest;
    manifest.models.estimator.type = "cwt_cnn";
    write_manifest(dir_.path(), manifest, {"weights.pt", "recovery.json"});
  }
  TempDir dir_;
};

TEST_F(Bundle, RoundTrip) {
  const Json manifest = verify_bundle(dir_.path());
  EXPECT_EQ(manifest["format"], "craft-bundle");
  EXPECT_EQ(manifest["models"]["estimator"]["type"], "cwt_cnn");
  EXPECT_EQ(manifest["files"].size(), 2u);
}

TEST_F(Bundle, TamperedFileIsRefused) {
  write_file_atomic(dir_.file("weights.pt"), "pretend weightz");
  const std::string e = error_of([&] { verify_bundle(dir_.path()); });
  EXPECT_NE(e.find(dir_.file("weights.pt") + ": sha256: expected"), std::string::npos) << e;
}

TEST_F(Bundle, MissingFileIsRefused) {
  std::remove(dir_.file("recovery.json").c_str());
  const std::string e = error_of([&] { verify_bundle(dir_.path()); });
  EXPECT_NE(e.find("recovery.json: listed in the manifest, but missing"), std::string::npos) << e;
}

TEST_F(Bundle, WrongVersionOrFormatIsRefused) {
  Json m = load_json_file(dir_.file("manifest.json"));
  m["format_version"] = 99;
  write_json_atomic(dir_.file("manifest.json"), m);
  std::string e = error_of([&] { verify_bundle(dir_.path()); });
  EXPECT_NE(e.find("format_version: expected 1 to 2"), std::string::npos) << e;
  EXPECT_NE(e.find("found 99"), std::string::npos) << e;
  m["format_version"] = 1;
  m["format"] = "zip";
  write_json_atomic(dir_.file("manifest.json"), m);
  e = error_of([&] { verify_bundle(dir_.path()); });
  EXPECT_NE(e.find("format: expected \"craft-bundle\", found \"zip\""), std::string::npos) << e;
}

TEST_F(Bundle, PathsOutsideTheBundleAreRefused) {
  Json m = load_json_file(dir_.file("manifest.json"));
  m["files"]["../etc/passwd"] = "00";
  write_json_atomic(dir_.file("manifest.json"), m);
  EXPECT_NE(error_of([&] { verify_bundle(dir_.path()); }).find("inside the bundle"),
            std::string::npos);
}

TEST(BundleFolder, MissingManifestOrFolder) {
  TempDir dir;
  EXPECT_NE(error_of([&] {
              verify_bundle(dir.path());
            }).find("manifest.json: expected the bundle's manifest"),
            std::string::npos);
  EXPECT_NE(error_of([&] { verify_bundle(dir.file("nope")); }).find("no such folder"),
            std::string::npos);
}

TEST(TensorShapes, EveryDifferenceIsListed) {
  const TensorShapes expected = {{"a.weight", {4, 3}}, {"a.bias", {4}}, {"b", {2}}};
  const TensorShapes found = {{"a.weight", {3, 4}}, {"a.bias", {4}}, {"c", {1}}};
  const std::string e = error_of([&] { check_tensor_shapes(expected, found, "w.pt"); });
  EXPECT_NE(e.find("3 tensor(s) differ"), std::string::npos) << e;
  EXPECT_NE(e.find("w.pt: a.weight: expected [4, 3], found [3, 4]"), std::string::npos) << e;
  EXPECT_NE(e.find("w.pt: b: expected [2], found nothing (missing)"), std::string::npos) << e;
  EXPECT_NE(e.find("w.pt: c: expected no such tensor, found [1]"), std::string::npos) << e;
  EXPECT_NO_THROW(check_tensor_shapes(expected, expected, "w.pt"));
  EXPECT_EQ(tensor_shapes_from_json(to_json(expected), "x"), expected);
}

}  // namespace
}  // namespace craft::runtime

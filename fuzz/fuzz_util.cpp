#include "fuzz_util.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/config.h"
#include "core/error.h"
#include "datasets/episode.h"
#include "domain/episode.h"
#include "runtime/bundle.h"

namespace craft::fuzz {
namespace {

class ScratchDir {
 public:
  ScratchDir() {
    const char* tmpdir = std::getenv("TMPDIR");
    std::string pattern = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/craft-fuzz-" +
                          std::to_string(::getpid()) + "-XXXXXX";
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
    path = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string path;
};

}  // namespace

const std::string& scratch_dir() {
  static const ScratchDir dir;
  return dir.path;
}

std::string write_scratch_file(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw std::runtime_error("cannot write " + path);
  return path;
}

std::string write_scratch_file(const std::string& name, const std::string& bytes) {
  return write_scratch_file(name, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

void read_episode_every_way(const std::string& path) {
  try {
    to_json(datasets::inspect_episode(path));
  } catch (const Error&) {
  }
  for (const bool images : {false, true}) {
    try {
      datasets::EpisodeReadOptions options;
      options.images = images;
      const Episode episode = datasets::read_episode(path, options);
      if (validate_episode(episode).empty()) tactile_step_ends(episode);
    } catch (const Error&) {
    }
  }
}

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

namespace {

/// A relative path of plain names: no "..", no leading '/', no empty or odd component.
bool safe_name(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.back() == '/') return false;
  if (name.find("..") != std::string::npos || name.find("//") != std::string::npos) return false;
  for (const char c : name) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '_' || c == '-' || c == '.' || c == '/';
    if (!plain) return false;
  }
  return true;
}

void fix_checksums(const std::string& dir) {
  const std::string manifest_path = dir + "/" + runtime::kManifestName;
  Json manifest;
  try {
    manifest = Json::parse(read_whole_file(manifest_path));
  } catch (const std::exception&) {
    return;  // no manifest, or not JSON: nothing to fix
  }
  if (!manifest.is_object() || !manifest.contains("files") || !manifest["files"].is_object()) {
    return;
  }
  for (auto& [name, sum] : manifest["files"].items()) {
    if (safe_name(name) && std::filesystem::is_regular_file(dir + "/" + name)) {
      sum = runtime::sha256_file(dir + "/" + name);
    }
  }
  std::ofstream(manifest_path, std::ios::trunc) << manifest.dump(2);
}

}  // namespace

PackedBundle unpack_bundle(const uint8_t* data, size_t size) {
  ByteReader in(data, size);
  PackedBundle pack;
  pack.fix_checksums = (in.u8() & 1) != 0;
  while (in.left() > 0) {
    std::string name = in.bytes(in.u8());
    std::string bytes = in.bytes(in.u32());
    if (safe_name(name)) pack.files.emplace_back(std::move(name), std::move(bytes));
  }
  return pack;
}

void write_bundle(const PackedBundle& pack, const std::string& dir) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const auto& [name, bytes] : pack.files) {
    const std::filesystem::path path = dir + "/" + name;
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    // A name that is also a folder (a/b after a) cannot be written: the bundle lacks it.
    if (ec || std::filesystem::is_directory(path)) continue;
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  }
  if (pack.fix_checksums) fix_checksums(dir);
}

}  // namespace craft::fuzz

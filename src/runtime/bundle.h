#pragma once
// The export bundle: a folder a robot's control process loads, described by manifest.json
// (runtime/manifest.h holds its fields).
//
//   manifest.json  {"format": "craft-bundle", "format_version": 2, ..., "files": {...}}
//   <weights>.pt   named-tensor files (torch.load reads them as plain dicts)
//   ...            recovery trajectory, configs
//
// Loading verifies before trusting anything: the format and version, every listed file's
// sha256, and later each tensor's name and shape against the manifest (torch's own loader
// checks none of these).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/config.h"

namespace craft::runtime {

/// Version 2 made the robot data (io.robot, recovery.type, safety); version 1 bundles still load.
inline constexpr int kBundleFormatVersion = 2;
inline constexpr const char* kBundleFormat = "craft-bundle";
inline constexpr const char* kManifestName = "manifest.json";

/// Lowercase hex sha256 of a file's bytes; Error naming the file when unreadable.
std::string sha256_file(const std::string& path);
std::string sha256_bytes(const std::string& bytes);

/// "2026-12-25T10:00:00Z".
std::string utc_now();

/// Reads dir/manifest.json and checks the format, the version and every file's checksum.
/// Error naming the bundle, the file and what differs. The manifest as JSON, unparsed
/// (runtime/manifest.h read_manifest parses it).
Json verify_bundle(const std::string& dir);

using TensorShapes = std::map<std::string, std::vector<int64_t>>;

/// {"name": [dims], ...} as the manifest stores a weight file's tensors.
Json to_json(const TensorShapes& shapes);
TensorShapes tensor_shapes_from_json(const Json& json, const std::string& where);

/// Error listing every tensor that is missing, unexpected or of another shape than
/// `expected`, naming `file`.
void check_tensor_shapes(const TensorShapes& expected, const TensorShapes& found,
                         const std::string& file);

}  // namespace craft::runtime

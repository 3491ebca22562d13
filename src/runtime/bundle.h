#pragma once
// The export bundle: a folder a robot's control process loads, described by manifest.json.
//
//   manifest.json  {"format": "craft-bundle", "format_version": 1, "library_version",
//                   "created_utc", "models": {...}, "io": {...}, "files": {rel_path: sha256}}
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
#include "domain/episode.h"

namespace craft::runtime {

inline constexpr int kBundleFormatVersion = 1;
inline constexpr const char* kBundleFormat = "craft-bundle";
inline constexpr const char* kManifestName = "manifest.json";

/// Lowercase hex sha256 of a file's bytes; Error naming the file when unreadable.
std::string sha256_file(const std::string& path);
std::string sha256_bytes(const std::string& bytes);

/// Writes `manifest` (without "files") to dir/manifest.json with "format", "format_version",
/// "library_version" and the sha256 of each of `files` (paths relative to dir), atomically.
void write_manifest(const std::string& dir, Json manifest, const std::vector<std::string>& files);

/// Reads dir/manifest.json and checks the format, the version and every file's checksum.
/// Error naming the bundle, the file and what differs.
Json verify_bundle(const std::string& dir);

/// The skin the bundle's estimator was trained on, from the manifest's "io": io.tactile.geometry,
/// or the paper's for a bundle from before skins were data.
TactileGeometry bundle_tactile_geometry(const Json& io, const std::string& manifest_path);

using TensorShapes = std::map<std::string, std::vector<int64_t>>;

/// {"name": [dims], ...} as the manifest stores a weight file's tensors.
Json to_json(const TensorShapes& shapes);
TensorShapes tensor_shapes_from_json(const Json& json, const std::string& where);

/// Error listing every tensor that is missing, unexpected or of another shape than
/// `expected`, naming `file`.
void check_tensor_shapes(const TensorShapes& expected, const TensorShapes& found,
                         const std::string& file);

}  // namespace craft::runtime

#include "runtime/bundle.h"

#include <openssl/evp.h>

#include <array>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>

#include "core/fs.h"
#include "core/ndarray.h"
#include "core/text.h"

namespace craft::runtime {

namespace {

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) {
    if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1) {
      throw Error("sha256: OpenSSL digest initialisation failed");
    }
  }
  void update(const void* data, size_t size) { EVP_DigestUpdate(ctx_.get(), data, size); }
  std::string hex() {
    std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
    unsigned int length = 0;
    EVP_DigestFinal_ex(ctx_.get(), digest.data(), &length);
    std::string out;
    char byte[3];
    for (unsigned int i = 0; i < length; ++i) {
      std::snprintf(byte, sizeof byte, "%02x", digest[i]);
      out += byte;
    }
    return out;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx_;
};

}  // namespace

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string sha256_bytes(const std::string& bytes) {
  Sha256 sha;
  sha.update(bytes.data(), bytes.size());
  return sha.hex();
}

std::string sha256_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open for checksumming");
  Sha256 sha;
  std::array<char, 1 << 16> buffer;
  while (in) {
    in.read(buffer.data(), buffer.size());
    sha.update(buffer.data(), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw Error(path + ": read error while checksumming");
  return sha.hex();
}

Json verify_bundle(const std::string& dir) {
  const std::string path = dir + "/" + kManifestName;
  if (!is_directory(dir)) throw Error(dir + ": expected a bundle folder, found no such folder");
  if (!path_exists(path)) {
    throw Error(path + ": expected the bundle's manifest, found no such file");
  }
  const Json manifest = load_json_file(path);
  if (!manifest.is_object()) throw Error(path + ": expected a JSON object");
  const auto format = manifest.value("format", Json());
  if (format != kBundleFormat) {
    throw Error(path + ": format: expected \"" + std::string(kBundleFormat) + "\", found " +
                format.dump());
  }
  const auto version = manifest.value("format_version", Json());
  if (!version.is_number_integer() || version.get<int>() < 1 ||
      version.get<int>() > kBundleFormatVersion) {
    throw Error(path + ": format_version: expected 1 to " + std::to_string(kBundleFormatVersion) +
                " (this build of craft " + CRAFT_VERSION + "), found " + version.dump());
  }
  const auto files = manifest.value("files", Json());
  if (!files.is_object() || files.empty()) {
    throw Error(path + ": files: expected an object of file -> sha256, found " + files.dump());
  }
  for (auto it = files.begin(); it != files.end(); ++it) {
    const std::string file = dir + "/" + it.key();
    if (it.key().find("..") != std::string::npos || it.key().empty() || it.key()[0] == '/') {
      throw Error(path + ": files: expected paths inside the bundle, found '" + it.key() + "'");
    }
    if (!path_exists(file)) throw Error(file + ": listed in the manifest, but missing");
    if (!it.value().is_string()) throw Error(path + ": files." + it.key() + ": expected a sha256");
    const std::string actual = sha256_file(file);
    if (actual != it.value().get<std::string>()) {
      throw Error(file + ": sha256: expected " + it.value().get<std::string>() +
                  " (manifest), found " + actual +
                  "; the file was modified or corrupted after export");
    }
  }
  return manifest;
}

Json to_json(const TensorShapes& shapes) {
  Json out = Json::object();
  for (const auto& [name, shape] : shapes) out[name] = shape;
  return out;
}

TensorShapes tensor_shapes_from_json(const Json& json, const std::string& where) {
  if (!json.is_object()) throw Error(where + ": expected an object of tensor name -> shape");
  TensorShapes shapes;
  for (auto it = json.begin(); it != json.end(); ++it) {
    if (!it.value().is_array()) throw Error(where + "." + it.key() + ": expected a shape array");
    std::vector<int64_t> shape;
    for (const auto& d : it.value()) {
      if (!d.is_number_integer()) throw Error(where + "." + it.key() + ": expected integer dims");
      shape.push_back(d.get<int64_t>());
    }
    shapes[it.key()] = shape;
  }
  return shapes;
}

void check_tensor_shapes(const TensorShapes& expected, const TensorShapes& found,
                         const std::string& file) {
  std::vector<std::string> problems;
  for (const auto& [name, shape] : expected) {
    auto it = found.find(name);
    if (it == found.end()) {
      problems.push_back(name + ": expected " + shape_string(shape) + ", found nothing (missing)");
    } else if (it->second != shape) {
      problems.push_back(name + ": expected " + shape_string(shape) + ", found " +
                         shape_string(it->second));
    }
  }
  for (const auto& [name, shape] : found) {
    if (!expected.count(name)) {
      problems.push_back(name + ": expected no such tensor, found " + shape_string(shape));
    }
  }
  if (problems.empty()) return;
  std::string message =
      file + ": " + std::to_string(problems.size()) + " tensor(s) differ from the manifest";
  for (const auto& p : problems) message += "\n  " + file + ": " + p;
  throw Error(message);
}

}  // namespace craft::runtime

#include "test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/fs.h"
#include "core/text.h"
#include "runtime/bundle.h"

namespace craft::test {

TempDir::TempDir(const std::string& tag) {
  const char* tmpdir = std::getenv("TMPDIR");
  const std::string root = tmpdir != nullptr && *tmpdir != '\0' ? tmpdir : "/tmp";
  std::string pattern = root + "/craft-" + tag + "-XXXXXX";
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

CommandResult run_command(const std::string& command) {
  TempDir dir;
  const std::string out = dir.file("out"), err = dir.file("err");
  const std::string full = "(" + command + ") >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

CommandResult run_craft(const std::string& args) {
  return run_command(std::string(CRAFT_CLI_PATH) + " " + args);
}

Episode make_episode(int64_t steps, double tactile_rate_hz, bool with_images) {
  Episode ep;
  ep.sim = true;
  ep.control_rate_hz = 50.0;
  ep.torque_condition = "sufficient";
  ep.task = "unscrew";
  const int64_t dim = 16;
  ep.qpos = NdArray<float>({steps, dim});
  ep.qvel = NdArray<float>({steps, dim});
  ep.action = NdArray<float>({steps, dim});
  for (int64_t i = 0; i < steps * dim; ++i) {
    ep.qpos.data[i] = 0.01f * static_cast<float>(i % 97);
    ep.qvel.data[i] = 0.001f * static_cast<float>(i % 13);
    ep.action.data[i] = 0.02f * static_cast<float>(i % 89);
  }
  if (with_images) {
    NdArray<uint8_t> frames({steps, 8, 10, 3});
    for (size_t i = 0; i < frames.data.size(); ++i) frames.data[i] = static_cast<uint8_t>(i * 7);
    ep.images["global"] = std::move(frames);
  }
  if (tactile_rate_hz > 0) {
    ep.tactile_rate_hz = tactile_rate_hz;
    const auto per_step = static_cast<int64_t>(std::llround(tactile_rate_hz / ep.control_rate_hz));
    const int64_t n = steps * per_step;
    ep.tactile = NdArray<float>({n, kTactileSensors, kMagnetometersPerSensor});
    for (int64_t i = 0; i < n; ++i) {
      for (int c = 0; c < kTactileSensors * kMagnetometersPerSensor; ++c) {
        ep.tactile.data[i * 10 + c] =
            40.0f + static_cast<float>(c) + std::sin(0.3f * static_cast<float>(i + c));
      }
    }
  }
  ep.labels.resize(static_cast<size_t>(steps));
  for (int64_t t = 0; t < steps; ++t) ep.labels[t] = static_cast<uint8_t>(t * 3 / steps);
  return ep;
}

std::string write_episodes(const std::string& dir, int count, int64_t steps, bool with_images,
                           const std::function<void(Episode&)>& edit) {
  make_dirs(dir);
  for (int i = 0; i < count; ++i) {
    Episode ep = make_episode(steps, 1000.0, with_images);
    ep.torque_condition = i % 2 ? "insufficient" : "sufficient";
    if (edit) edit(ep);
    datasets::write_episode(dir + "/episode_" + std::to_string(i) + ".hdf5", ep);
  }
  return dir;
}

void rewrite_manifest(const std::string& bundle_dir, Json manifest) {
  for (auto& [file, sum] : manifest["files"].items()) {
    sum = runtime::sha256_file(bundle_dir + "/" + file);
  }
  write_json_atomic(bundle_dir + "/manifest.json", manifest);
}

bool python_has(const std::string& modules) {
  std::string imports;
  std::istringstream in(modules);
  for (std::string m; in >> m;) imports += "import " + m + ";";
  return run_command("/usr/bin/python3 -c '" + imports + "'").exit_code == 0;
}

std::string python_missing(const std::string& modules) {
  std::string packages;
  for (const std::string& m : split(modules, ' ')) {
    if (!m.empty()) packages += (packages.empty() ? "python3-" : ", python3-") + m;
  }
  return std::string(CRAFT_TEST_PYTHON) + " lacks " + modules + " (Debian's " + packages +
         "; bash scripts/install_deps.sh installs them)";
}

}  // namespace craft::test

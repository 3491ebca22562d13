#include "core/fs.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace craft {

namespace fs = std::filesystem;

namespace {

std::atomic<int> temp_counter{0};

/// 0, or the errno of a failed fsync.
int fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return 0;
  const int result = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return result;
}

}  // namespace

AtomicOutput::AtomicOutput(std::string destination) : destination_(std::move(destination)) {
  const fs::path dest(destination_);
  const fs::path dir = dest.has_parent_path() ? dest.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) {
    throw Error(destination_ + ": cannot write: folder '" + dir.string() + "' does not exist");
  }
  temp_path_ = (dir / ("." + dest.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                       std::to_string(temp_counter++)))
                   .string();
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) ::unlink(temp_path_.c_str());
}

void AtomicOutput::commit() {
  // A full disk can surface only here (delayed allocation): then nothing is renamed into place.
  if (const int error = fsync_path(temp_path_, false); error != 0) {
    throw Error(destination_ + ": cannot flush to disk: " + std::strerror(error));
  }
  if (::rename(temp_path_.c_str(), destination_.c_str()) != 0) {
    throw Error(destination_ +
                ": cannot rename temporary file into place: " + std::strerror(errno));
  }
  committed_ = true;
  const fs::path dir = fs::path(destination_).parent_path();
  fsync_path(dir.empty() ? "." : dir.string(), true);
}

int remove_stale_temporaries(const std::string& dir) {
  int removed = 0;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    // ".<name>.tmp.<pid>.<n>", as the constructor names them.
    const std::string name = entry.path().filename().string();
    const size_t tmp = name.rfind(".tmp.");
    if (name.empty() || name[0] != '.' || tmp == std::string::npos) continue;
    const size_t dot = name.find('.', tmp + 5);
    if (dot == std::string::npos) continue;
    const std::string pid_text = name.substr(tmp + 5, dot - tmp - 5);
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;
    if (fs::remove(entry.path(), error)) ++removed;
  }
  return removed;
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  AtomicOutput out(path);
  {
    std::ofstream file(out.temp_path(), std::ios::binary);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    file.close();
    if (!file) throw Error(path + ": write failed: " + std::strerror(errno));
  }
  out.commit();
}

void link_file_atomic(const std::string& from, const std::string& to) {
  AtomicOutput out(to);
  std::error_code error;
  fs::create_hard_link(from, out.temp_path(), error);
  if (error) {
    error.clear();
    fs::copy_file(from, out.temp_path(), error);
    if (error) throw Error(to + ": cannot copy " + from + ": " + error.message());
  }
  out.commit();
}

void write_json_atomic(const std::string& path, const Json& value) {
  write_file_atomic(path, value.dump(2) + "\n");
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void make_dirs(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw Error(dir + ": cannot create folder: " + (ec ? ec.message() : "not a folder"));
  }
}

std::string base_name(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

bool path_exists(const std::string& path) {
  return fs::exists(path);
}
bool is_directory(const std::string& path) {
  return fs::is_directory(path);
}

namespace {

std::string executable_dir() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  return error ? std::string() : self.parent_path().string();
}

}  // namespace

std::string data_path(const std::string& relative) {
  std::vector<std::string> roots;
  if (const char* env = std::getenv("CRAFT_DATA_DIR"); env != nullptr && *env != '\0') {
    roots.emplace_back(env);
  }
  if (const std::string dir = executable_dir(); !dir.empty()) {
    roots.push_back((fs::path(dir).parent_path() / "share" / "craft").string());
  }
  roots.emplace_back(CRAFT_SOURCE_DIR);
  std::string tried;
  for (const std::string& root : roots) {
    const std::string candidate = (fs::path(root) / relative).string();
    if (path_exists(candidate)) return candidate;
    tried += (tried.empty() ? "" : ", ") + candidate;
  }
  throw Error("CRAFT data file '" + relative + "' not found: tried " + tried +
              " (set CRAFT_DATA_DIR to the folder that holds assets/ and configs/)");
}

std::string config_file_path(const std::string& path) {
  if (path.empty() || path_exists(path) || fs::path(path).is_absolute()) return path;
  try {
    return data_path(path);
  } catch (const Error&) {
    return path;
  }
}

std::string data_dir() {
  return fs::path(data_path("assets/unscrew.xml")).parent_path().parent_path().string();
}

}  // namespace craft

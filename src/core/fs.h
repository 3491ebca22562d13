#pragma once
// Atomic outputs: every file the toolkit writes goes to a temporary name in the same folder
// and is renamed over the destination only once complete, so a crash or an error never leaves
// a partial file behind.

#include <string>

#include "core/config.h"

namespace craft {

/// A temporary sibling of `destination`; commit() fsyncs and renames it into place, and the
/// destructor removes it when commit() was never reached.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::string destination);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  /// Where to write: "<dir>/.<name>.tmp.<pid>.<n>".
  const std::string& temp_path() const { return temp_path_; }
  const std::string& destination() const { return destination_; }
  void commit();

 private:
  std::string destination_;
  std::string temp_path_;
  bool committed_ = false;
};

/// Removes the AtomicOutput temporaries in `dir` whose writing process is gone (killed during
/// a save); returns how many. A live process's temporary is left alone.
int remove_stale_temporaries(const std::string& dir);

void write_file_atomic(const std::string& path, const std::string& bytes);
/// Makes `to` the file `from` is (a hard link, or a copy where the file system has none),
/// replacing `to` atomically. Safe because every writer here replaces a file by renaming a new
/// one over it, so a later write of either name leaves the other as it was.
void link_file_atomic(const std::string& from, const std::string& to);
void write_json_atomic(const std::string& path, const Json& value);
std::string read_file(const std::string& path);

/// Creates `dir` and its parents; Error naming the folder when that fails.
void make_dirs(const std::string& dir);
bool path_exists(const std::string& path);
/// The last component of a path ("data/episode_000.hdf5" -> "episode_000.hdf5").
std::string base_name(const std::string& path);
bool is_directory(const std::string& path);

/// A file of CRAFT's data (`relative` to the data root: "assets/unscrew.xml",
/// "configs/act_cpu.json"). Looked up in $CRAFT_DATA_DIR, then beside the running program
/// (<prefix>/share/craft of an install), then in the source tree it was built from. Error
/// naming every place tried when none has it.
std::string data_path(const std::string& relative);
/// The folder data_path finds the simulator's scene in: where CRAFT's data comes from.
std::string data_dir();

/// A config file given on a command line: `path` as given when it exists (or is absolute),
/// else the shipped file of that relative name (data_path: "configs/act_cpu.json" from any
/// folder), else `path` as given (so that the error names what the user typed).
std::string config_file_path(const std::string& path);

}  // namespace craft

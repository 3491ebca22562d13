#include "datasets/episode.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>

#include "core/fs.h"
#include "core/text.h"
#include "hdf5/hdf5_util.h"
#include "recorder/episode_layout.h"

namespace craft::datasets {

namespace {

using namespace episode_paths;

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Reading.

struct Loaded {
  EpisodeSummary summary;
  Episode episode;
  RecoveryReport recovery;
};

template <class T>
void keep_rows(NdArray<T>& array, int64_t rows) {
  if (array.empty() || array.dim(0) <= rows) return;
  array.data.resize(static_cast<size_t>(rows * array.row_size()));
  array.shape[0] = rows;
}

/// Cuts an unfinished recording's streams to its complete control steps: those with qpos, qvel,
/// action, a time and every camera's frame; the tactile samples up to the last one's time.
RecoveryReport keep_complete_steps(Episode& ep) {
  RecoveryReport r;
  auto rows = [](const auto& array) { return array.empty() ? int64_t{0} : array.dim(0); };
  std::vector<int64_t> lengths{rows(ep.qpos), rows(ep.qvel), rows(ep.action),
                               static_cast<int64_t>(ep.t.size())};
  for (const auto& [camera, frames] : ep.images) lengths.push_back(rows(frames));
  r.steps_kept = *std::min_element(lengths.begin(), lengths.end());
  r.steps_found = *std::max_element(lengths.begin(), lengths.end());
  keep_rows(ep.qpos, r.steps_kept);
  keep_rows(ep.qvel, r.steps_kept);
  keep_rows(ep.action, r.steps_kept);
  for (auto& [camera, frames] : ep.images) keep_rows(frames, r.steps_kept);
  ep.t.resize(static_cast<size_t>(r.steps_kept));
  r.tactile_found = rows(ep.tactile);
  if (ep.has_tactile()) {
    const auto timed = std::min(r.tactile_found, static_cast<int64_t>(ep.tactile_t.size()));
    const auto end = ep.t.empty() ? ep.tactile_t.begin()
                                  : std::upper_bound(ep.tactile_t.begin(),
                                                     ep.tactile_t.begin() + timed, ep.t.back());
    r.tactile_kept = end - ep.tactile_t.begin();
    keep_rows(ep.tactile, r.tactile_kept);
    ep.tactile_t.resize(static_cast<size_t>(r.tactile_kept));
  }
  if (ep.has_tactile() && r.tactile_kept == 0) {  // no sample by the last kept step: no stream
    ep.tactile = {};
    ep.tactile_t.clear();
    ep.tactile_rate_hz = 0.0;
    ep.tactile_layout_mm = {};
    ep.tactile_names.clear();
  }
  r.kept_s = ep.t.empty() ? 0.0 : ep.t.back() - ep.t.front() + 1.0 / ep.control_rate_hz;
  ep.labels.clear();
  return r;
}

/// Structural checks of one dataset (`size` 0: any element size, as for strings). Returns whether
/// it exists with the right type and rank; adds a problem (and marks it broken) when it exists but
/// is wrong, or is required and absent.
bool check_dataset(hid_t file, const std::string& path, bool required, H5T_class_t cls, size_t size,
                   bool is_signed, const std::vector<int>& ranks, const std::string& expected,
                   hdf5::DatasetInfo& info, Loaded& out, std::set<std::string>& broken) {
  info = hdf5::dataset_info(file, path);
  if (!info.exists) {
    if (required) {
      out.summary.problems.push_back({path, expected, "nothing (missing)"});
      broken.insert(path);
    }
    return false;
  }
  const bool type_ok = info.type_class == cls && (size == 0 || info.type_size == size) &&
                       (cls != H5T_INTEGER || info.is_signed == is_signed);
  const bool rank_ok =
      std::find(ranks.begin(), ranks.end(), static_cast<int>(info.shape.size())) != ranks.end();
  if (!type_ok || !rank_ok) {
    out.summary.problems.push_back(
        {path, expected, info.type_name + " " + shape_string(info.shape)});
    broken.insert(path);
    return false;
  }
  return true;
}

template <typename T>
bool read_array(hid_t file, const std::string& path, hid_t mem_type,
                const std::vector<int64_t>& shape, std::vector<T>& data, Loaded& out,
                std::set<std::string>& broken) {
  data.assign(static_cast<size_t>(NdArray<T>::count(shape)), T{});
  if (data.empty()) return true;
  const std::string error = hdf5::read_dataset(file, path, mem_type, data.data());
  if (!error.empty()) {
    out.summary.problems.push_back({path, "readable data", error});
    broken.insert(path);
    data.clear();
    return false;
  }
  return true;
}

std::vector<std::string> group_members(hid_t file, const char* path) {
  std::vector<std::string> names;
  if (!hdf5::link_exists(file, path)) return names;
  hdf5::Handle group(H5Gopen2(file, path, H5P_DEFAULT), H5Gclose);
  if (!group.valid()) return names;
  H5G_info_t info;
  if (H5Gget_info(group.get(), &info) < 0) return names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t length = H5Lget_name_by_idx(group.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i,
                                              nullptr, 0, H5P_DEFAULT);
    if (length <= 0) continue;
    std::string name(static_cast<size_t>(length) + 1, '\0');
    H5Lget_name_by_idx(group.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<size_t>(length));
    names.push_back(name);
  }
  return names;
}

void read_root_attributes(hid_t file, Loaded& out, std::set<std::string>& broken) {
  auto& problems = out.summary.problems;
  Episode& ep = out.episode;
  auto attribute = [&](const char* name) {
    hdf5::AttributeValue v = hdf5::read_attribute(file, name);
    if (v.exists && !v.error.empty()) {
      problems.push_back({std::string("attribute ") + name, "a readable scalar", v.error});
      v.exists = false;
    } else if (v.exists && !v.scalar) {
      problems.push_back({std::string("attribute ") + name, "a scalar", "an array"});
      v.exists = false;
    }
    return v;
  };
  auto number = [&](const char* name, const char* expected, double& target) {
    const hdf5::AttributeValue v = attribute(name);
    if (!v.exists) return false;
    if (!v.is_number) {
      problems.push_back(
          {std::string("attribute ") + name, expected, v.type_name + " \"" + v.text + "\""});
      return false;
    }
    target = v.number;
    return true;
  };
  auto text = [&](const char* name, std::string& target) {
    const hdf5::AttributeValue v = attribute(name);
    if (!v.exists) return;
    if (!v.is_string) {
      problems.push_back({std::string("attribute ") + name, "a string", v.type_name});
      return;
    }
    target = v.text;
  };

  double sim = 0.0;
  if (number("sim", "a bool", sim)) {
    if (sim != 0.0 && sim != 1.0) {
      problems.push_back({"attribute sim", "a bool (true/false or 0/1)", number_text(sim)});
    }
    ep.sim = sim != 0.0;
  }
  double format = 0.0;
  ep.craft_format = 0;
  if (number("craft_format", "an integer (1)", format)) {
    // Also a value past int (Inf included), which the cast below could not represent.
    if (format != std::floor(format) || std::fabs(format) > std::numeric_limits<int>::max()) {
      problems.push_back({"attribute craft_format", "an integer (1)", number_text(format)});
    } else {
      ep.craft_format = static_cast<int>(format);
    }
  }
  number("control_rate_hz", "a number (Hz)", ep.control_rate_hz);
  if (number("tactile_rate_hz", "a number (Hz)", ep.tactile_rate_hz) &&
      !valid_rate_hz(ep.tactile_rate_hz)) {
    problems.push_back(
        {"attribute tactile_rate_hz", "a positive rate in Hz", number_text(ep.tactile_rate_hz)});
    broken.insert("attribute tactile_rate_hz");
  }
  text("torque_condition", ep.torque_condition);
  text("task", ep.task);
  text("labels_source", ep.labels_source);
  text("outcome", ep.outcome);
}

/// Checks that path is a non-empty regular file with an HDF5 signature; adds a problem if not.
bool is_hdf5_file(const std::string& path, std::vector<EpisodeProblem>& problems) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    problems.push_back({"file", "an existing episode file", "no such file"});
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    problems.push_back({"file", "a regular file", "a folder or special file"});
    return false;
  }
  if (st.st_size == 0) {
    problems.push_back({"file", "an HDF5 episode file", "an empty file (0 bytes)"});
    return false;
  }
  hdf5::silence_errors();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    problems.push_back({"file", "an HDF5 file", "no HDF5 signature (not an HDF5 file)"});
    return false;
  }
  return true;
}

/// qpos, qvel and action: the required per-step arrays.
void read_step_arrays(hid_t f, Loaded& out, std::set<std::string>& broken) {
  Episode& ep = out.episode;
  hdf5::DatasetInfo info;
  const bool qpos_ok =
      check_dataset(f, kQpos, true, H5T_FLOAT, 4, true, {2}, "float32 [T, D]", info, out, broken);
  if (qpos_ok) {
    ep.qpos.shape = info.shape;
    read_array(f, kQpos, H5T_NATIVE_FLOAT, info.shape, ep.qpos.data, out, broken);
  } else if (info.shape.size() == 2) {
    ep.qpos.shape = info.shape;
  }
  if (check_dataset(f, kQvel, true, H5T_FLOAT, 4, true, {2}, "float32 [T, D]", info, out, broken)) {
    ep.qvel.shape = info.shape;
    read_array(f, kQvel, H5T_NATIVE_FLOAT, info.shape, ep.qvel.data, out, broken);
  }
  if (check_dataset(f, kAction, true, H5T_FLOAT, 4, true, {2}, "float32 [T, A]", info, out,
                    broken)) {
    ep.action.shape = info.shape;
    read_array(f, kAction, H5T_NATIVE_FLOAT, info.shape, ep.action.data, out, broken);
  }
}

/// Every camera's frames (their pixels only where the reader wants them), then a problem for each
/// requested camera that the file lacks.
void read_images(hid_t f, const EpisodeReadOptions& options, Loaded& out,
                 std::set<std::string>& broken) {
  Episode& ep = out.episode;
  hdf5::DatasetInfo info;
  for (const auto& camera : group_members(f, kImages)) {
    const std::string object = std::string(kImages) + "/" + camera;
    if (!check_dataset(f, object, true, H5T_INTEGER, 1, false, {4}, "uint8 [T, H, W, 3] RGB", info,
                       out, broken)) {
      continue;
    }
    NdArray<uint8_t>& frames = ep.images[camera];
    frames.shape = info.shape;
    const bool wanted = options.images && (options.cameras.empty() ||
                                           std::find(options.cameras.begin(), options.cameras.end(),
                                                     camera) != options.cameras.end());
    if (wanted) read_array(f, object, H5T_NATIVE_UINT8, info.shape, frames.data, out, broken);
  }
  for (const auto& camera : options.cameras) {
    if (!ep.images.count(camera) && !broken.count(std::string(kImages) + "/" + camera)) {
      std::vector<std::string> names;
      for (const auto& [name, frames] : ep.images) names.push_back(name);
      out.summary.problems.push_back(
          {std::string(kImages) + "/" + camera, "a camera requested by the reader",
           "nothing (cameras here: " + join(names) + ")" + did_you_mean(camera, names)});
    }
  }
}

/// An optional 1-D string dataset of names.
void read_names(hid_t f, const char* path, const char* expected, std::vector<std::string>& names,
                Loaded& out, std::set<std::string>& broken) {
  hdf5::DatasetInfo info;
  if (!check_dataset(f, path, false, H5T_STRING, 0, false, {1}, expected, info, out, broken)) {
    return;
  }
  const std::string error = hdf5::read_strings(f, path, names);
  if (!error.empty()) {
    out.summary.problems.push_back({path, "readable strings", error});
    broken.insert(path);
  }
}

/// The optional arrays: tactile samples, the taxel layout and sensor names, the two time bases
/// and the labels.
void read_optional_arrays(hid_t f, Loaded& out, std::set<std::string>& broken) {
  Episode& ep = out.episode;
  hdf5::DatasetInfo info;
  if (check_dataset(f, kTactile, false, H5T_FLOAT, 4, true, {3, 4},
                    "float32 [N, S, M] (S sensors x M taxels) or [N, S, M, 3] field vectors", info,
                    out, broken)) {
    out.summary.tactile_shape = info.shape;
    ep.tactile.shape = info.shape;
    read_array(f, kTactile, H5T_NATIVE_FLOAT, info.shape, ep.tactile.data, out, broken);
  }
  if (check_dataset(f, kLayout, false, H5T_FLOAT, 4, true, {2, 3},
                    "float32 [M, 2] or [S, M, 2] (x, y in mm)", info, out, broken)) {
    ep.tactile_layout_mm.shape = info.shape;
    read_array(f, kLayout, H5T_NATIVE_FLOAT, info.shape, ep.tactile_layout_mm.data, out, broken);
  }
  read_names(f, kTactileNames, "strings [S] (one name per sensor)", ep.tactile_names, out, broken);
  read_names(f, kJointNames, "strings [D] (one name per joint)", ep.joint_names, out, broken);
  read_names(f, kActionNames, "strings [A] (one name per action entry)", ep.action_names, out,
             broken);
  if (check_dataset(f, kTimes, false, H5T_FLOAT, 8, true, {1}, "float64 [T] (s)", info, out,
                    broken)) {
    read_array(f, kTimes, H5T_NATIVE_DOUBLE, info.shape, ep.t, out, broken);
  }
  if (check_dataset(f, kTactileTimes, false, H5T_FLOAT, 8, true, {1}, "float64 [N] (s)", info, out,
                    broken)) {
    read_array(f, kTactileTimes, H5T_NATIVE_DOUBLE, info.shape, ep.tactile_t, out, broken);
  }
  if (check_dataset(f, kLabels, false, H5T_INTEGER, 1, false, {1}, "uint8 [T]", info, out,
                    broken)) {
    read_array(f, kLabels, H5T_NATIVE_UINT8, info.shape, ep.labels, out, broken);
    out.summary.has_labels = true;
  }
}

/// Copies the loaded episode's attributes and sizes into its summary.
void summarize(Loaded& out) {
  const Episode& ep = out.episode;
  EpisodeSummary& s = out.summary;
  s.sim = ep.sim;
  s.craft_format = ep.craft_format;
  s.control_rate_hz = ep.control_rate_hz;
  s.tactile_rate_hz = ep.tactile_rate_hz;
  s.torque_condition = ep.torque_condition;
  s.task = ep.task;
  s.labels_source = ep.labels_source;
  s.outcome = ep.outcome;
  s.num_steps = ep.num_steps();
  s.qpos_dim = ep.qpos.rank() == 2 ? ep.qpos.dim(1) : 0;
  s.action_dim = ep.action.rank() == 2 ? ep.action.dim(1) : 0;
  s.num_tactile_samples = ep.num_tactile_samples();
  s.has_timestamps = !ep.t.empty();
  if (s.problems.empty() && ep.has_tactile()) s.tactile_geometry = tactile_geometry(ep);
  if (s.problems.empty()) s.robot = episode_robot(ep);
  for (uint8_t label : ep.labels) {
    if (label < kNumAffordances) ++s.label_counts[label];
  }
}

/// Opens `path` to read. A recording whose recorder has not closed it (stopped, or still
/// recording) opens only as a live file's reader: it is reported unfinished, and read on only
/// when `recovering`.
hdf5::Handle open_file(const std::string& path, bool recovering, Loaded& out) {
  auto& problems = out.summary.problems;
  hdf5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file.valid()) return file;
  const std::string why = hdf5::error_stack_message();
  hdf5::Handle live(H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT),
                    H5Fclose);
  if (!live.valid()) {
    problems.push_back(
        {"file", "a readable HDF5 file", "an unreadable one (truncated or corrupt): " + why});
    return live;
  }
  out.summary.unfinished = true;
  if (recovering) return live;
  problems.push_back({"file", "a closed recording",
                      "an unfinished one (its recorder stopped before closing it, or is still "
                      "recording): `craft inspect --recover " +
                          path + "` keeps its complete control steps"});
  return hdf5::Handle();
}

void load_file(const std::string& path, const EpisodeReadOptions& options, Loaded& out,
               bool recovering = false) {
  out.summary.path = path;
  auto& problems = out.summary.problems;
  if (!is_hdf5_file(path, problems)) return;
  hdf5::Handle file = open_file(path, recovering, out);
  if (!file.valid()) return;
  const hid_t f = file.get();
  std::set<std::string> broken;
  read_root_attributes(f, out, broken);
  read_step_arrays(f, out, broken);
  read_images(f, options, out, broken);
  read_optional_arrays(f, out, broken);
  if (recovering) out.recovery = keep_complete_steps(out.episode);
  for (auto& p : validate_episode(out.episode, broken)) problems.push_back(std::move(p));
  summarize(out);
}

/// [S, M] or [S, M, 3]; empty without tactile data.
std::vector<int64_t> tactile_sample_shape(const Episode& ep) {
  if (!ep.has_tactile()) return {};
  return {ep.tactile.shape.begin() + 1, ep.tactile.shape.end()};
}

}  // namespace

void write_episode(const std::string& path, const Episode& ep, const EpisodeWriteOptions& options) {
  auto problems = validate_episode(ep);
  for (const auto& [camera, frames] : ep.images) {
    if (static_cast<int64_t>(frames.data.size()) != NdArray<uint8_t>::count(frames.shape)) {
      problems.push_back(
          {std::string(kImages) + "/" + camera,
           std::to_string(NdArray<uint8_t>::count(frames.shape)) + " bytes of pixels",
           std::to_string(frames.data.size())});
    }
  }
  if (!problems.empty()) throw EpisodeError(path, problems);
  if (options.image_gzip_level < 0 || options.image_gzip_level > 9) {
    throw Error(path + ": image_gzip_level: expected 0-9, found " +
                std::to_string(options.image_gzip_level));
  }
  hdf5::silence_errors();
  AtomicOutput out(path);
  {
    hdf5::Handle file(H5Fcreate(out.temp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                      H5Fclose);
    if (!file.valid()) {
      throw Error(path + ": cannot create HDF5 file: " + hdf5::error_stack_message());
    }
    const hid_t f = file.get();
    recorder::write_root_attributes(f, ep, tactile_sample_shape(ep), path);

    hdf5::Handle obs = hdf5::create_group(f, "observations", path);
    hdf5::write_dataset(obs.get(), "qpos", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, ep.qpos.shape,
                        ep.qpos.data.data(), path);
    hdf5::write_dataset(obs.get(), "qvel", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, ep.qvel.shape,
                        ep.qvel.data.data(), path);
    hdf5::Handle images = hdf5::create_group(obs.get(), "images", path);
    for (const auto& [camera, frames] : ep.images) {
      hdf5::write_dataset(images.get(), camera, H5T_NATIVE_UINT8, H5T_STD_U8LE, frames.shape,
                          frames.data.data(), path, options.image_gzip_level, true);
    }
    if (ep.has_tactile()) {
      hdf5::write_dataset(obs.get(), "tactile", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, ep.tactile.shape,
                          ep.tactile.data.data(), path);
    }
    recorder::write_names(f, obs.get(), ep, path);
    if (!ep.t.empty()) {
      hdf5::write_dataset(obs.get(), "t", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE,
                          {static_cast<int64_t>(ep.t.size())}, ep.t.data(), path);
    }
    if (!ep.tactile_t.empty()) {
      hdf5::write_dataset(obs.get(), "tactile_t", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE,
                          {static_cast<int64_t>(ep.tactile_t.size())}, ep.tactile_t.data(), path);
    }
    hdf5::write_dataset(f, "action", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, ep.action.shape,
                        ep.action.data.data(), path);
    if (!ep.labels.empty()) {
      hdf5::Handle labels = hdf5::create_group(f, "labels", path);
      hdf5::write_dataset(labels.get(), "affordance", H5T_NATIVE_UINT8, H5T_STD_U8LE,
                          {static_cast<int64_t>(ep.labels.size())}, ep.labels.data(), path);
    }
    obs.reset();
    images.reset();
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) {
      throw Error(path + ": cannot flush HDF5 file: " + hdf5::error_stack_message());
    }
  }
  out.commit();
}

Episode read_episode(const std::string& path, const EpisodeReadOptions& options,
                     EpisodeSummary* summary) {
  Loaded loaded;
  load_file(path, options, loaded);
  if (!loaded.summary.problems.empty()) throw EpisodeError(path, loaded.summary.problems);
  if (summary) *summary = loaded.summary;
  if (!options.images) loaded.episode.images.clear();
  for (auto it = loaded.episode.images.begin(); it != loaded.episode.images.end();) {
    it = it->second.data.empty() ? loaded.episode.images.erase(it) : std::next(it);
  }
  return std::move(loaded.episode);
}

RecoveryReport recover_episode(const std::string& path) {
  Loaded loaded;
  load_file(path, {}, loaded, true);
  if (!loaded.summary.unfinished && loaded.summary.problems.empty()) {
    throw Error(path +
                ": expected an unfinished recording, found a closed episode file: "
                "there is nothing to recover");
  }
  if (!loaded.summary.problems.empty()) throw EpisodeError(path, loaded.summary.problems);
  if (loaded.recovery.steps_kept == 0) {
    throw Error(path +
                ": an unfinished recording without one complete control step: there is "
                "nothing to keep");
  }
  write_episode(path, loaded.episode);
  loaded.recovery.path = path;
  return loaded.recovery;
}

EpisodeSummary inspect_episode(const std::string& path) {
  Loaded loaded;
  EpisodeReadOptions options;
  options.images = false;
  load_file(path, options, loaded);
  return std::move(loaded.summary);
}

namespace {

/// "taxels within x [-5, 5], y [-5, 5] mm": enough to tell layouts apart in a message.
std::string tactile_layout_text(const TactileGeometry& g) {
  float lo[2] = {0, 0}, hi[2] = {0, 0};
  for (size_t i = 0; i < g.layout_mm.size(); ++i) {
    const size_t axis = i % 2;
    lo[axis] = i < 2 ? g.layout_mm[i] : std::min(lo[axis], g.layout_mm[i]);
    hi[axis] = i < 2 ? g.layout_mm[i] : std::max(hi[axis], g.layout_mm[i]);
  }
  return "taxels within x [" + number_text(lo[0]) + ", " + number_text(hi[0]) + "], y [" +
         number_text(lo[1]) + ", " + number_text(hi[1]) + "] mm";
}

}  // namespace

std::vector<TactileGeometryGroup> group_by_tactile_geometry(
    const std::vector<std::pair<std::string, TactileGeometry>>& files) {
  std::vector<TactileGeometryGroup> groups;
  for (const auto& file : files) {
    const TactileGeometry& geometry = file.second;
    auto same = [&](const TactileGeometryGroup& g) {
      return g.geometry.same_counts(geometry) && g.geometry.layout_mm == geometry.layout_mm;
    };
    auto it = std::find_if(groups.begin(), groups.end(), same);
    if (it == groups.end()) it = groups.insert(groups.end(), {geometry, {}});
    it->files.push_back(file.first);
  }
  return groups;
}

TactileGeometry require_one_tactile_geometry(
    const std::string& dataset, const std::vector<std::pair<std::string, TactileGeometry>>& files) {
  const auto groups = group_by_tactile_geometry(files);
  CRAFT_DEMAND(!groups.empty(), "require_one_tactile_geometry: at least one file");
  if (groups.size() == 1) return groups.front().geometry;
  std::string message = dataset + ": expected one tactile geometry in the dataset, found " +
                        std::to_string(groups.size()) + ":";
  for (const auto& g : groups) {
    std::vector<std::string> names;
    for (size_t i = 0; i < g.files.size() && i < 3; ++i) names.push_back(base_name(g.files[i]));
    if (g.files.size() > 3) names.push_back("and " + std::to_string(g.files.size() - 3) + " more");
    message +=
        "\n  " + g.geometry.text() + ", " + tactile_layout_text(g.geometry) + ": " + join(names);
  }
  throw Error(message);
}

std::vector<RobotGroup> group_by_robot(
    const std::vector<std::pair<std::string, RobotDescription>>& files) {
  std::vector<RobotGroup> groups;
  for (const auto& entry : files) {
    const RobotDescription& robot = entry.second;
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const RobotGroup& g) { return g.robot.same_robot(robot); });
    if (it == groups.end()) it = groups.insert(groups.end(), {robot, {}});
    it->files.push_back(entry.first);
  }
  return groups;
}

RobotDescription require_one_robot(
    const std::string& dataset,
    const std::vector<std::pair<std::string, RobotDescription>>& files) {
  const auto groups = group_by_robot(files);
  CRAFT_DEMAND(!groups.empty(), "require_one_robot: at least one file");
  if (groups.size() == 1) return groups.front().robot;
  std::string message = dataset + ": expected one robot (joints, actions and cameras) in the " +
                        "dataset, found " + std::to_string(groups.size()) + ":";
  for (const auto& g : groups) {
    std::vector<std::string> names;
    for (size_t i = 0; i < g.files.size() && i < 3; ++i) names.push_back(base_name(g.files[i]));
    if (g.files.size() > 3) names.push_back("and " + std::to_string(g.files.size() - 3) + " more");
    message += "\n  " + g.robot.text() + ": " + join(names);
  }
  throw Error(message);
}

std::vector<CommandRange> dataset_command_ranges(const std::vector<std::string>& files) {
  std::vector<CommandRange> ranges;
  EpisodeReadOptions read;
  read.images = false;
  for (const auto& file : files) {
    widen_command_ranges(ranges, episode_command_ranges(read_episode(file, read)));
  }
  return ranges;
}

RobotDescription dataset_robot(const std::vector<std::string>& files) {
  std::vector<std::pair<std::string, RobotDescription>> robots;
  for (const auto& file : files) {
    const EpisodeSummary summary = inspect_episode(file);
    if (summary.valid()) robots.emplace_back(file, summary.robot);
  }
  const std::string dataset =
      files.empty() ? std::string("dataset") : fs::path(files.front()).parent_path().string();
  if (robots.empty()) {
    throw Error(dataset + ": expected valid episodes to read the robot from, found none of " +
                std::to_string(files.size()) + " (craft inspect lists their problems)");
  }
  return require_one_robot(dataset, robots);
}

std::vector<std::string> list_episode_files(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw Error(path + ": no such file or folder");
  if (!fs::is_directory(status)) return {path};
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".hdf5" || ext == ".h5") &&
        entry.path().filename().string()[0] != '.') {
      files.push_back(entry.path().string());
    }
  }
  if (ec) throw Error(path + ": cannot list folder: " + ec.message());
  if (files.empty()) throw Error(path + ": expected episode files (*.hdf5, *.h5), found none");
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace craft::datasets

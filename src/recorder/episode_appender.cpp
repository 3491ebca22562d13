#include "recorder/episode_appender.h"

#include <algorithm>

#include "core/error.h"
#include "recorder/episode_layout.h"

namespace craft::recorder {

namespace {

using namespace episode_paths;

constexpr int64_t kStepChunkRows = 256;
constexpr int64_t kTactileChunkBytes = 64 * 1024;
/// Frames received ahead of the newest step, beyond which the oldest are settled as skipped.
constexpr size_t kMaxPendingFrames = 64;

int64_t product(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

}  // namespace

EpisodeAppender::EpisodeAppender(const std::string& path, EpisodeLayout layout)
    : path_(path), layout_(std::move(layout)) {
  hdf5::silence_errors();
  file_ = hdf5::create_swmr_file(path_, path_);
  write_root_attributes(file_.get(), layout_.header, layout_.tactile_sample_shape, path_);
  create_streams();
  if (H5Fstart_swmr_write(file_.get()) < 0) {
    throw Error(path_ + ": cannot start appending (SWMR): " + hdf5::error_stack_message());
  }
}

void EpisodeAppender::create_streams() {
  const hid_t f = file_.get();
  hdf5::Handle obs = hdf5::create_group(f, "observations", path_);
  auto rows = [&](Rows& r, hid_t parent, const char* name, hid_t file_type, hid_t mem_type,
                  std::vector<int64_t> row_shape, int64_t chunk_rows) {
    r.dataset = hdf5::create_appendable(parent, name, file_type, row_shape, chunk_rows, 0, path_);
    r.mem_type = mem_type;
    r.row_values = product(row_shape);
    r.row_shape = std::move(row_shape);
  };
  rows(qpos_, obs.get(), "qpos", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {layout_.joints},
       kStepChunkRows);
  rows(qvel_, obs.get(), "qvel", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {layout_.joints},
       kStepChunkRows);
  rows(times_, obs.get(), "t", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, kStepChunkRows);
  rows(action_, f, "action", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {layout_.actions}, kStepChunkRows);
  if (!layout_.tactile_sample_shape.empty()) {
    const int64_t row_bytes = product(layout_.tactile_sample_shape) * 4;
    const int64_t chunk_rows = std::max<int64_t>(1, kTactileChunkBytes / row_bytes);
    rows(tactile_, obs.get(), "tactile", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
         layout_.tactile_sample_shape, chunk_rows);
    rows(tactile_times_, obs.get(), "tactile_t", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, chunk_rows);
  }
  hdf5::Handle images = hdf5::create_group(obs.get(), "images", path_);
  for (const CameraLayout& c : layout_.cameras) {
    CameraState state;
    state.frame_shape = {c.height, c.width, 3};
    state.dataset = hdf5::create_appendable(images.get(), c.name, H5T_STD_U8LE, state.frame_shape,
                                            1, layout_.image_gzip_level, path_);
    cameras_.push_back(std::move(state));
  }
  write_names(f, obs.get(), layout_.header, path_);
}

void EpisodeAppender::add_tactile(const double* times_s, const float* values, int64_t samples) {
  tactile_.floats.insert(tactile_.floats.end(), values, values + samples * tactile_.row_values);
  tactile_times_.doubles.insert(tactile_times_.doubles.end(), times_s, times_s + samples);
  if (static_cast<int64_t>(tactile_times_.doubles.size()) * tactile_.row_values * 4 >=
      kTactileChunkBytes) {
    write_rows(tactile_);
    write_rows(tactile_times_);
  }
}

void EpisodeAppender::add_step(double time_s, const float* qpos, const float* qvel,
                               const float* action) {
  qpos_.floats.insert(qpos_.floats.end(), qpos, qpos + layout_.joints);
  qvel_.floats.insert(qvel_.floats.end(), qvel, qvel + layout_.joints);
  action_.floats.insert(action_.floats.end(), action, action + layout_.actions);
  times_.doubles.push_back(time_s);
  step_times_.push_back(time_s);
  step_arrivals_.push_back(std::chrono::steady_clock::now());
  if (static_cast<int64_t>(times_.doubles.size()) >= kStepChunkRows) {
    for (Rows* r : {&qpos_, &qvel_, &action_, &times_}) write_rows(*r);
  }
  settle_frames(false);
}

void EpisodeAppender::add_frame(int64_t camera, double time_s, std::vector<uint8_t> rgb) {
  CameraState& c = cameras_[static_cast<size_t>(camera)];
  c.pending.push_back({time_s, std::move(rgb)});
  while (c.pending.size() > kMaxPendingFrames) {
    if (c.has_held && !c.held_used) ++frames_skipped_;
    c.held = std::move(c.pending.front());
    c.pending.pop_front();
    c.has_held = true;
    c.held_used = false;
  }
  settle_frames(false);
}

void EpisodeAppender::write_rows(Rows& r) {
  if (!r.dataset.valid()) return;
  const bool floats = r.mem_type == H5T_NATIVE_FLOAT;
  const auto values = static_cast<int64_t>(floats ? r.floats.size() : r.doubles.size());
  const int64_t n = values / r.row_values;
  if (n == 0) return;
  const void* data = floats ? static_cast<const void*>(r.floats.data()) : r.doubles.data();
  hdf5::append_rows(r.dataset.get(), r.mem_type, r.written, n, r.row_shape, data, path_);
  r.written += n;
  r.floats.clear();
  r.doubles.clear();
}

bool EpisodeAppender::settle_one(CameraState& c, bool final) {
  const double step_s = step_times_[static_cast<size_t>(c.written)];
  while (!c.pending.empty() && c.pending.front().time_s <= step_s) {
    if (c.has_held && !c.held_used) ++frames_skipped_;
    c.held = std::move(c.pending.front());
    c.pending.pop_front();
    c.has_held = true;
    c.held_used = false;
  }
  // A frame at or before this step may still be on its way, unless a later one came first or
  // the step has waited long enough.
  const std::chrono::duration<double> age =
      std::chrono::steady_clock::now() - step_arrivals_[static_cast<size_t>(c.written)];
  const bool waited = age.count() > layout_.frame_wait_s;
  if (c.pending.empty() && !final && !waited) return false;
  if (!c.has_held) {
    if (c.pending.empty()) return false;    // no frame yet at all
    c.held = std::move(c.pending.front());  // the camera started after this step
    c.pending.pop_front();
    c.has_held = true;
    c.held_used = false;
  }
  if (c.held_used) ++frames_repeated_;
  hdf5::append_rows(c.dataset.get(), H5T_NATIVE_UINT8, c.written, 1, c.frame_shape,
                    c.held.rgb.data(), path_);
  c.held_used = true;
  ++c.written;
  return true;
}

void EpisodeAppender::settle_frames(bool final) {
  for (CameraState& c : cameras_) {
    while (c.written < steps() && settle_one(c, final)) {
    }
  }
}

void EpisodeAppender::flush() {
  for (Rows* r : {&qpos_, &qvel_, &action_, &times_, &tactile_, &tactile_times_}) write_rows(*r);
  settle_frames(false);
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) {
    throw Error(path_ + ": cannot flush: " + hdf5::error_stack_message());
  }
}

void EpisodeAppender::finish() {
  for (Rows* r : {&qpos_, &qvel_, &action_, &times_, &tactile_, &tactile_times_}) write_rows(*r);
  settle_frames(true);
  for (const CameraState& c : cameras_) {  // received after the last step, or never taken
    frames_skipped_ += static_cast<int64_t>(c.pending.size()) + (c.has_held && !c.held_used);
  }
  for (size_t i = 0; i < cameras_.size(); ++i) {
    if (cameras_[i].written < steps()) {
      throw Error(path_ + ": " + kImages + "/" + layout_.cameras[i].name +
                  ": expected a frame for each of the " + std::to_string(steps()) +
                  " steps, found none: the camera sent no frame");
    }
  }
  cameras_.clear();
  for (Rows* r : {&qpos_, &qvel_, &action_, &times_, &tactile_, &tactile_times_}) {
    r->dataset.reset();
  }
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) {
    throw Error(path_ + ": cannot flush: " + hdf5::error_stack_message());
  }
  file_.reset();
}

void write_ending(const std::string& path, const FileEnding& ending) {
  hdf5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) throw Error(path + ": cannot reopen to close: " + hdf5::error_stack_message());
  const hid_t f = file.get();
  if (!ending.labels.empty()) {
    hdf5::Handle labels = hdf5::create_group(f, "labels", path);
    hdf5::write_dataset(labels.get(), "affordance", H5T_NATIVE_UINT8, H5T_STD_U8LE,
                        {static_cast<int64_t>(ending.labels.size())}, ending.labels.data(), path);
  }
  if (!ending.labels_source.empty()) {
    hdf5::write_attribute_string(f, "labels_source", ending.labels_source, path);
  }
  if (!ending.outcome.empty()) hdf5::write_attribute_string(f, "outcome", ending.outcome, path);
  if (ending.drop_tactile) {
    for (const char* object : {kTactile, kTactileTimes, kLayout, kTactileNames}) {
      if (hdf5::link_exists(f, object) && H5Ldelete(f, object, H5P_DEFAULT) < 0) {
        throw Error(path + ": cannot remove the empty " + object + ": " +
                    hdf5::error_stack_message());
      }
    }
    H5Adelete(f, "tactile_rate_hz");
    hdf5::write_attribute_int(f, "craft_format", ending.craft_format, path);
  }
  for (const auto& [name, hz] : ending.rates_hz) {
    hdf5::write_attribute_double(f, name.c_str(), hz, path);
  }
  if (!ending.attributes.empty()) {
    hdf5::Handle metadata = hdf5::create_group(f, "metadata", path);
    for (const auto& [key, value] : ending.attributes) {
      hdf5::write_attribute_string(metadata.get(), key.c_str(), value, path);
    }
  }
  if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) {
    throw Error(path + ": cannot flush: " + hdf5::error_stack_message());
  }
}

}  // namespace craft::recorder

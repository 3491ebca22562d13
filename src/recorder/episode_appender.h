#pragma once
// The recorder's file side: an episode file whose streams grow as they arrive. It is written in
// HDF5's single-writer / multiple-reader mode, so the file on disk is readable at every flush
// and a killed writer leaves every row it flushed. One thread uses it (the recorder's writer).

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "domain/episode.h"
#include "hdf5/hdf5_util.h"

namespace craft::recorder {

struct CameraLayout {
  std::string name;
  int64_t height = 0;
  int64_t width = 0;
};

/// What the file holds: the header's attributes and names, and the shapes of its streams.
struct EpisodeLayout {
  Episode header;                             ///< attributes and names; its arrays are empty
  std::vector<int64_t> tactile_sample_shape;  ///< [S, M] or [S, M, 3]; empty: no skin
  int64_t joints = 0;
  int64_t actions = 0;
  std::vector<CameraLayout> cameras;
  int image_gzip_level = 1;
  /// How long (wall time) a step waits for a later camera frame, which would say that no frame
  /// at or before its time is still on its way, before it takes the newest one received.
  double frame_wait_s = 0.5;
};

class EpisodeAppender {
 public:
  /// Creates `path` with the layout's attributes, names and empty streams. Error on failure.
  EpisodeAppender(const std::string& path, EpisodeLayout layout);

  void add_tactile(const double* times_s, const float* values, int64_t samples);
  void add_step(double time_s, const float* qpos, const float* qvel, const float* action);
  void add_frame(int64_t camera, double time_s, std::vector<uint8_t> rgb);
  /// Writes every buffered row and the frames whose steps are settled, and flushes the file.
  void flush();
  /// Writes the rest (each step's frame settled with what has arrived) and closes the file.
  /// Error when a camera sent no frame for steps that need one.
  void finish();

  int64_t steps() const { return static_cast<int64_t>(step_times_.size()); }
  int64_t frames_repeated() const { return frames_repeated_; }
  int64_t frames_skipped() const { return frames_skipped_; }

 private:
  struct Frame {
    double time_s = 0.0;
    std::vector<uint8_t> rgb;
  };
  struct CameraState {
    hdf5::Handle dataset;
    std::vector<int64_t> frame_shape;  ///< [H, W, 3]
    std::deque<Frame> pending;         ///< received, newer than the steps settled so far
    Frame held;                        ///< the newest frame at or before the next step
    bool has_held = false;
    bool held_used = false;
    int64_t written = 0;
  };
  /// Rows buffered for one growing dataset, written a chunk at a time.
  struct Rows {
    hdf5::Handle dataset;
    hid_t mem_type = -1;
    std::vector<int64_t> row_shape;
    int64_t row_values = 1;
    int64_t written = 0;
    std::vector<float> floats;
    std::vector<double> doubles;
  };

  void create_streams();
  void write_rows(Rows& rows);
  void settle_frames(bool final);
  bool settle_one(CameraState& camera, bool final);

  std::string path_;
  EpisodeLayout layout_;
  hdf5::Handle file_;
  Rows qpos_, qvel_, action_, times_, tactile_, tactile_times_;
  std::vector<CameraState> cameras_;
  std::vector<double> step_times_;
  std::vector<std::chrono::steady_clock::time_point> step_arrivals_;  ///< when each step came
  int64_t frames_repeated_ = 0;
  int64_t frames_skipped_ = 0;
};

/// What close() adds to a finished stream file (a normal write, after the appending ended).
struct FileEnding {
  std::vector<uint8_t> labels;
  std::string labels_source;
  std::string outcome;  ///< "" = not stored
  std::vector<std::pair<std::string, std::string>> attributes;
  /// Rates to write over the header's, where the streams' own median differed ("" names none).
  std::map<std::string, double> rates_hz;
  /// The skin sent nothing: remove its empty stream, its rate and names, and write craft_format.
  bool drop_tactile = false;
  int craft_format = 0;
};

/// Adds `ending` to the closed stream file `path`. Error on failure.
void write_ending(const std::string& path, const FileEnding& ending);

}  // namespace craft::recorder

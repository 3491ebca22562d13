#pragma once
// An MP4 of a closed-loop rollout: the cameras side by side at the control rate, under a strip
// with the time, the confirmed z and the runtime's mode. Frames are streamed to the encoder as
// the rollout runs, so a 30 s rollout never holds its 1500 frames in memory.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/ndarray.h"

namespace craft::rollout {

class RolloutVideo {
 public:
  /// Opens `path` (written to a temporary file, renamed on finish()) for frames of
  /// `num_cameras` images of [height, width, 3] at `fps`. Error naming the path when the
  /// encoder cannot open it.
  RolloutVideo(const std::string& path, int num_cameras, int64_t height, int64_t width, double fps);
  ~RolloutVideo();
  RolloutVideo(const RolloutVideo&) = delete;
  RolloutVideo& operator=(const RolloutVideo&) = delete;

  /// Appends one frame. `cameras` holds num_cameras RGB images of the opened size; a missing
  /// one (nullptr) is drawn black. `z` is an affordance label, `mode` a runtime::Mode.
  void add(const std::vector<const NdArray<uint8_t>*>& cameras, double t_s, int z, int mode);
  /// Closes the encoder and moves the file into place.
  void finish();
  int64_t frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace craft::rollout

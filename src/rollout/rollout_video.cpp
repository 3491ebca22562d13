#include "rollout/rollout_video.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "craft/runtime.h"
#include "datasets/episode.h"
#include "viz/plot.h"

namespace craft::rollout {

namespace {

constexpr int kStripHeight = 22;

}  // namespace

struct RolloutVideo::Impl {
  explicit Impl(const std::string& path) : out(path), encoder_path(out.temp_path() + ".mp4") {}
  ~Impl() {
    if (!finished) std::remove(encoder_path.c_str());
  }
  AtomicOutput out;
  // FFmpeg picks the container from the file name, so the encoder writes "<temp>.mp4".
  std::string encoder_path;
  cv::VideoWriter writer;
  cv::Mat canvas;
  int num_cameras = 0;
  int height = 0;
  int width = 0;
  int64_t frames = 0;
  bool finished = false;
};

RolloutVideo::RolloutVideo(const std::string& path, int num_cameras, int64_t height, int64_t width,
                           double fps)
    : impl_(std::make_unique<Impl>(path)) {
  if (num_cameras < 1 || height < 1 || width < 1 || !(fps > 0.0)) {
    throw Error(path + ": video: expected >= 1 camera of a positive size at fps > 0, found " +
                std::to_string(num_cameras) + " x " + std::to_string(height) + "x" +
                std::to_string(width) + " at " + std::to_string(fps));
  }
  Impl& v = *impl_;
  v.num_cameras = num_cameras;
  v.height = static_cast<int>(height);
  v.width = static_cast<int>(width);
  // H.264 encoders want even sizes.
  const int canvas_w = (num_cameras * v.width + 1) / 2 * 2;
  const int canvas_h = (v.height + kStripHeight + 1) / 2 * 2;
  v.canvas = cv::Mat(canvas_h, canvas_w, CV_8UC3, cv::Scalar(0, 0, 0));
  v.writer.open(v.encoder_path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                v.canvas.size());
  if (!v.writer.isOpened()) {
    throw Error(path +
                ": expected a writable MP4 (OpenCV's FFmpeg encoder, mp4v), found that "
                "the encoder could not open " +
                v.encoder_path);
  }
}

RolloutVideo::~RolloutVideo() = default;

void RolloutVideo::add(const std::vector<const NdArray<uint8_t>*>& cameras, double t_s, int z,
                       int mode) {
  Impl& v = *impl_;
  CRAFT_DEMAND(!v.finished, "RolloutVideo::add after finish()");
  CRAFT_DEMAND(static_cast<int>(cameras.size()) == v.num_cameras,
               "RolloutVideo::add: wrong camera count");
  v.canvas.setTo(cv::Scalar(0, 0, 0));
  for (int c = 0; c < v.num_cameras; ++c) {
    const NdArray<uint8_t>* image = cameras[static_cast<size_t>(c)];
    if (image == nullptr) continue;
    CRAFT_DEMAND(image->dim(0) == v.height && image->dim(1) == v.width,
                 "RolloutVideo::add: camera image of another size");
    const cv::Mat rgb(v.height, v.width, CV_8UC3, const_cast<uint8_t*>(image->data.data()));
    cv::Mat bgr = v.canvas(cv::Rect(c * v.width, kStripHeight, v.width, v.height));
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  }
  char label[160];
  std::snprintf(label, sizeof label, "t %5.2f s   z %s   mode %s", t_s, affordance_name(z),
                runtime::mode_name(static_cast<runtime::Mode>(mode)));
  cv::rectangle(v.canvas, cv::Rect(0, 0, v.canvas.cols, kStripHeight), viz::kWhite, cv::FILLED);
  cv::rectangle(v.canvas, cv::Rect(0, 0, 14, kStripHeight), viz::kAffordanceColors[z], cv::FILLED);
  viz::text(v.canvas, label, {20, 15}, 0.42);
  v.writer.write(v.canvas);
  ++v.frames;
}

void RolloutVideo::finish() {
  Impl& v = *impl_;
  if (v.finished) return;
  v.writer.release();
  if (std::rename(v.encoder_path.c_str(), v.out.temp_path().c_str()) != 0) {
    throw Error(v.out.destination() + ": could not move the encoded video " + v.encoder_path +
                " into place");
  }
  v.finished = true;
  v.out.commit();
}

int64_t RolloutVideo::frames() const {
  return impl_->frames;
}

}  // namespace craft::rollout

// The rollout MP4: frames decode back (FFmpeg through OpenCV) with the cameras where they were
// drawn, the file appears only on finish(), and an unwritable path is refused.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "rollout/rollout_video.h"
#include "test_util.h"

namespace craft::rollout {
namespace {

namespace fs = std::filesystem;

NdArray<uint8_t> solid(int64_t h, int64_t w, uint8_t r, uint8_t g, uint8_t b) {
  NdArray<uint8_t> image({h, w, 3});
  for (int64_t i = 0; i < h * w; ++i) {
    image.data[3 * i] = r;
    image.data[3 * i + 1] = g;
    image.data[3 * i + 2] = b;
  }
  return image;
}

TEST(RolloutVideo, FramesDecodeWithTheCamerasInPlace) {
  test::TempDir dir;
  const std::string path = dir.file("rollout_000.mp4");
  const NdArray<uint8_t> red = solid(48, 64, 255, 0, 0);
  {
    RolloutVideo video(path, 2, 48, 64, 50.0);
    for (int k = 0; k < 12; ++k) video.add({&red, nullptr}, 0.02 * k, 1, 0);
    EXPECT_FALSE(fs::exists(path)) << "the video appeared before finish()";
    video.finish();
    EXPECT_EQ(video.frames(), 12);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1)
      << "temporary files were left behind";

  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) {
    ++frames;
    ASSERT_EQ(frame.cols, 128);
    ASSERT_EQ(frame.rows, 70);                           // 48 + the 22-pixel strip
    const cv::Vec3b left = frame.at<cv::Vec3b>(45, 32);  // BGR
    const cv::Vec3b right = frame.at<cv::Vec3b>(45, 96);
    EXPECT_GT(left[2], 200);
    EXPECT_LT(left[1], 60);
    EXPECT_LT(right[2] + right[1] + right[0], 60) << "a missing camera is drawn black";
  }
  EXPECT_EQ(frames, 12);
}

TEST(RolloutVideo, UnfinishedVideoLeavesNoFile) {
  test::TempDir dir;
  const NdArray<uint8_t> grey = solid(16, 16, 128, 128, 128);
  {
    RolloutVideo video(dir.file("v.mp4"), 1, 16, 16, 50.0);
    video.add({&grey}, 0.0, 0, 0);
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 0);
}

TEST(RolloutVideo, UnwritablePathIsRefused) {
  test::TempDir dir;
  const std::string path = dir.file("missing/folder/v.mp4");
  try {
    RolloutVideo video(path, 1, 16, 16, 50.0);
    FAIL() << "an unwritable video path was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace craft::rollout

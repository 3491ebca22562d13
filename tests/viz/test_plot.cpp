// The drawing primitives the pictures share: the colour map against matplotlib's viridis, where
// the affordance band puts each step, and the PNG writer.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "test_util.h"
#include "viz/plot.h"

namespace craft::viz {
namespace {

/// |a - b| <= tol per channel, BGR.
void expect_bgr_near(const cv::Vec3b& a, const cv::Vec3b& b, int tol) {
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(a[c], b[c], tol) << "channel " << c << ": " << a << " vs " << b;
  }
}

TEST(Colorize, MapsTheRangeOntoViridisWithRowZeroAtTheBottom) {
  // matplotlib's viridis(0) = #440154 and viridis(1) = #fde725, as BGR.
  const cv::Vec3b low(84, 1, 68), high(37, 231, 253);
  const std::vector<float> data = {2.0f, 4.0f,   // row 0
                                   4.0f, 2.0f};  // row 1
  const cv::Mat plain = colorize(data.data(), 2, 2, 2.0, 4.0, false);
  ASSERT_EQ(plain.size(), cv::Size(2, 2));
  expect_bgr_near(plain.at<cv::Vec3b>(0, 0), low, 2);
  expect_bgr_near(plain.at<cv::Vec3b>(0, 1), high, 2);
  const cv::Mat flipped = colorize(data.data(), 2, 2, 2.0, 4.0, true);
  expect_bgr_near(flipped.at<cv::Vec3b>(1, 0), low, 2);
  expect_bgr_near(flipped.at<cv::Vec3b>(0, 0), high, 2);
}

TEST(Minmax, GivesTheRangeAndNeverAnEmptyOne) {
  const std::vector<float> data = {3.0f, -1.0f, 2.0f};
  double lo = 0, hi = 0;
  minmax(data.data(), data.size(), lo, hi);
  EXPECT_EQ(lo, -1.0);
  EXPECT_EQ(hi, 3.0);
  const std::vector<float> flat = {5.0f, 5.0f};
  minmax(flat.data(), flat.size(), lo, hi);
  EXPECT_EQ(lo, 5.0);
  EXPECT_GT(hi, lo);
}

TEST(AffordanceBand, PaintsEachStepInItsClassColourAtItsTime) {
  cv::Mat canvas(40, 300, CV_8UC3, kWhite);
  // One step a second over 3 s across 300 px: each class takes 100 px, in step order.
  draw_affordance_band(canvas, cv::Rect(0, 0, 300, 20), {2, 0, 1}, 1.0, 3.0, false);
  const int order[] = {2, 0, 1};
  for (int k = 0; k < 3; ++k) {
    const cv::Scalar& want = kAffordanceColors[order[k]];
    const cv::Vec3b got = canvas.at<cv::Vec3b>(10, 50 + 100 * k);
    expect_bgr_near(got, cv::Vec3b(want[0], want[1], want[2]), 0);
  }
  // Below the band the canvas is untouched.
  expect_bgr_near(canvas.at<cv::Vec3b>(30, 150), cv::Vec3b(255, 255, 255), 0);
}

TEST(SavePng, WritesThePixelsAndLeavesNoTemporaryFile) {
  const test::TempDir dir("viz");
  cv::Mat image(8, 12, CV_8UC3, cv::Scalar(10, 20, 30));
  image.at<cv::Vec3b>(3, 4) = cv::Vec3b(200, 100, 0);
  save_png(dir.file("a.png"), image);
  const cv::Mat back = cv::imread(dir.file("a.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "a.png");
  }
  EXPECT_EQ(files, 1);
}

}  // namespace
}  // namespace craft::viz

#include "viz/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"

namespace craft::viz {

namespace {
constexpr int kColormap = cv::COLORMAP_VIRIDIS;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
}  // namespace

const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kGrid(200, 200, 200);
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kAffordanceColors[kNumAffordances] = {
    cv::Scalar(170, 170, 170), cv::Scalar(80, 175, 60), cv::Scalar(60, 60, 220)};

std::string fmt(double v, const char* spec) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, spec, v);
  return buffer;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& color,
          int thickness) {
  cv::putText(img, s, at, kFont, scale, color, thickness, cv::LINE_AA);
}

int text_width(const std::string& s, double scale) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, 1, &base).width;
}

void text_aligned(cv::Mat& img, const std::string& s, cv::Point at, int align, double scale) {
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  const int dx = align == 1 ? size.width : size.width / 2;
  text(img, s, {at.x - dx, at.y + size.height / 2}, scale);
}

cv::Mat colorize(const float* data, int h, int w, double vmin, double vmax, bool flip) {
  cv::Mat values(h, w, CV_32F, const_cast<float*>(data));
  cv::Mat scaled;
  const double span = vmax > vmin ? vmax - vmin : 1.0;
  values.convertTo(scaled, CV_8U, 255.0 / span, -vmin * 255.0 / span);
  cv::Mat colored;
  cv::applyColorMap(scaled, colored, kColormap);
  if (flip) cv::flip(colored, colored, 0);
  return colored;
}

void blit(cv::Mat& canvas, const cv::Rect& r, const cv::Mat& image) {
  cv::Mat resized;
  cv::resize(image, resized, r.size(), 0, 0, cv::INTER_NEAREST);
  resized.copyTo(canvas(r));
  cv::rectangle(canvas, r, kInk, 1);
}

void colorbar(cv::Mat& canvas, const cv::Rect& r, double vmin, double vmax,
              const std::string& label) {
  cv::Mat ramp(256, 1, CV_8U);
  for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(255 - i) = static_cast<uint8_t>(i);
  cv::Mat colored;
  cv::applyColorMap(ramp, colored, kColormap);
  blit(canvas, r, colored);
  for (int i = 0; i <= 4; ++i) {
    const double v = vmin + (vmax - vmin) * i / 4.0;
    const int y = r.y + r.height - static_cast<int>(std::lround(r.height * i / 4.0));
    cv::line(canvas, {r.x + r.width, y}, {r.x + r.width + 4, y}, kInk);
    text(canvas, fmt(v), {r.x + r.width + 7, y + 4}, 0.38);
  }
  text(canvas, label, {r.x - 4, r.y - 8}, 0.38);
}

void minmax(const float* data, size_t n, double& lo, double& hi) {
  lo = 1e300;
  hi = -1e300;
  for (size_t i = 0; i < n; ++i) {
    lo = std::min(lo, static_cast<double>(data[i]));
    hi = std::max(hi, static_cast<double>(data[i]));
  }
  if (!(hi > lo)) hi = lo + 1e-6;
}

void frequency_axis(cv::Mat& canvas, const cv::Rect& r, double lo, double hi) {
  for (double f : {5.0, 10.0, 20.0, 50.0, 100.0, 150.0, 200.0}) {
    if (f < lo * 0.999 || f > hi * 1.001) continue;
    const double u = std::log(f / lo) / std::log(hi / lo);
    const int y = r.y + r.height - static_cast<int>(std::lround(u * r.height));
    cv::line(canvas, {r.x - 4, y}, {r.x, y}, kInk);
    text_aligned(canvas, fmt(f, "%g"), {r.x - 6, y}, 1, 0.38);
  }
}

void time_axis(cv::Mat& canvas, const cv::Rect& r, double t0, double t1, int ticks) {
  for (int i = 0; i <= ticks; ++i) {
    const double t = t0 + (t1 - t0) * i / ticks;
    const int x = r.x + static_cast<int>(std::lround(r.width * static_cast<double>(i) / ticks));
    cv::line(canvas, {x, r.y + r.height}, {x, r.y + r.height + 4}, kInk);
    text_aligned(canvas, fmt(t, "%.2f"), {x, r.y + r.height + 14}, 0, 0.36);
  }
}

void save_png(const std::string& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path + ": could not encode PNG");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

void draw_magnitudes(cv::Mat& canvas, const cv::Rect& r, const Episode& episode,
                     double duration_s) {
  cv::rectangle(canvas, r, kInk, 1);
  const int64_t n = episode.num_tactile_samples();
  if (n == 0) return;
  const double rate = episode.tactile_rate_hz;
  const NdArray<float> magnitudes = tactile_magnitudes(episode);
  double lo, hi;
  minmax(magnitudes.data.data(), magnitudes.data.size(), lo, hi);
  const int64_t taxels = magnitudes.dim(2), channels = magnitudes.dim(1) * taxels;
  for (int64_t ch = 0; ch < channels; ++ch) {
    // Blues for the first sensor, reds for the others, a shade per taxel.
    const double shade = static_cast<double>(ch % taxels) / static_cast<double>(taxels);
    const cv::Scalar color = ch < taxels ? cv::Scalar(180 - 125 * shade, 90 + 50 * shade, 20)
                                         : cv::Scalar(20, 90 + 75 * shade, 230 - 100 * shade);
    std::vector<cv::Point> points;
    for (int px = 0; px < r.width; ++px) {
      const double t = duration_s * px / r.width;
      const auto i = std::min<int64_t>(n - 1, static_cast<int64_t>(t * rate));
      const double v = magnitudes.data[static_cast<size_t>(i * channels + ch)];
      points.emplace_back(
          r.x + px, r.y + r.height - static_cast<int>((v - lo) / (hi - lo) * (r.height - 4)) - 2);
    }
    cv::polylines(canvas, points, false, color, 1, cv::LINE_AA);
  }
  text(canvas, "|B| (uT)", {r.x - 75, r.y - 6}, 0.38);
  text_aligned(canvas, fmt(hi), {r.x - 6, r.y + 4}, 1, 0.36);
  text_aligned(canvas, fmt(lo), {r.x - 6, r.y + r.height - 4}, 1, 0.36);
  const TactileGeometry skin = tactile_geometry(episode);
  std::string legend = "blue: " + skin.names.front();
  if (skin.sensors > 1)
    legend +=
        ", orange: " + join(std::vector<std::string>(skin.names.begin() + 1, skin.names.end()));
  legend += " (" + std::to_string(skin.taxels) + (skin.taxels == 1 ? " taxel" : " taxels") +
            (skin.sensors > 1 ? " each)" : ")");
  text(canvas, legend, {r.x + 5, r.y + 14}, 0.38);
}

void draw_scalogram_strip(cv::Mat& canvas, const cv::Rect& r,
                          const signals::TactileEpisodeTransform& transform, int group, int band,
                          double duration_s, int colorbar_x) {
  const signals::TactileTransformConfig& c = transform.config();
  const int f = c.image_height, w = c.image_width;
  const double rate = c.tactile_rate_hz;
  cv::rectangle(canvas, r, kGrid, cv::FILLED);
  std::vector<NdArray<float>> frames;
  double flo = 1e300, fhi = -1e300;
  const size_t offset = static_cast<size_t>((group * 2 + band) * f * w);
  for (int64_t i = 0; i < transform.num_frames(); ++i) {
    frames.push_back(transform.frame(i));
    double a, b;
    minmax(frames.back().data.data() + offset, static_cast<size_t>(f * w), a, b);
    flo = std::min(flo, a);
    fhi = std::max(fhi, b);
  }
  const auto x_of = [&](double t) {
    return r.x + static_cast<int>(std::lround(std::clamp(t / duration_s, 0.0, 1.0) * r.width));
  };
  for (size_t i = 0; i < frames.size(); ++i) {
    const double t1 =
        static_cast<double>(transform.frame_end_sample(static_cast<int64_t>(i))) / rate;
    const double t0 = t1 - static_cast<double>(c.frame_samples()) / rate;
    const int x0 = x_of(t0), x1 = std::max(x_of(t1), x0 + 1);
    const cv::Mat img = colorize(frames[i].data.data() + offset, f, w, flo, fhi, true);
    cv::Mat resized;
    cv::resize(img, resized, {x1 - x0, r.height}, 0, 0, cv::INTER_AREA);
    resized.copyTo(canvas(cv::Rect(x0, r.y, x1 - x0, r.height)));
  }
  cv::rectangle(canvas, r, kInk, 1);
  const double blo = band == 0 ? c.ra1_low_hz : c.ra2_low_hz;
  const double bhi = band == 0 ? c.ra1_high_hz : c.ra2_high_hz;
  frequency_axis(canvas, r, blo, bhi);
  const std::vector<std::string> groups = c.ra_group_names(transform.geometry());
  text(canvas,
       groups.at(static_cast<size_t>(group)) + " " + (band == 0 ? "RA1" : "RA2") + ", f (Hz)",
       {r.x, r.y - 6}, 0.42);
  if (!frames.empty()) colorbar(canvas, {colorbar_x, r.y, 14, r.height}, flo, fhi, "");
}

void draw_affordance_band(cv::Mat& canvas, const cv::Rect& r, const std::vector<uint8_t>& codes,
                          double control_rate_hz, double duration_s, bool legend) {
  const auto x_of = [&](double t) {
    return r.x + static_cast<int>(std::lround(std::clamp(t / duration_s, 0.0, 1.0) * r.width));
  };
  for (size_t t = 0; t < codes.size(); ++t) {
    const int x0 = x_of(static_cast<double>(t) / control_rate_hz);
    const int x1 = std::max(x_of(static_cast<double>(t + 1) / control_rate_hz), x0 + 1);
    cv::rectangle(canvas, cv::Rect(x0, r.y, x1 - x0, r.height),
                  kAffordanceColors[std::min<int>(codes[t], kNumAffordances - 1)], cv::FILLED);
  }
  cv::rectangle(canvas, r, kInk, 1);
  if (!legend) return;
  for (int i = 0; i < kNumAffordances; ++i) {
    cv::rectangle(canvas, cv::Rect(r.x + 10 + 150 * i, r.y + r.height + 30, 14, 14),
                  kAffordanceColors[i], cv::FILLED);
    text(canvas, affordance_name(i), {r.x + 30 + 150 * i, r.y + r.height + 42}, 0.42);
  }
}

}  // namespace craft::viz

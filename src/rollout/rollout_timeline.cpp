#include "rollout/rollout_timeline.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "craft/runtime.h"
#include "viz/plot.h"

namespace craft::rollout {

namespace {

using namespace viz;

constexpr int kMaxFrames = 8;

const cv::Scalar kModeColors[3] = {cv::Scalar(205, 170, 110), cv::Scalar(40, 140, 245),
                                   cv::Scalar(60, 210, 230)};

/// Up to kMaxFrames camera frames spread evenly over the rollout.
std::vector<size_t> pick_frames(const std::vector<CameraFrame>& frames) {
  std::vector<size_t> picked;
  if (frames.empty()) return picked;
  const size_t n = std::min<size_t>(kMaxFrames, frames.size());
  for (size_t i = 0; i < n; ++i) {
    const size_t index = n == 1 ? 0 : i * (frames.size() - 1) / (n - 1);
    if (picked.empty() || picked.back() != index) picked.push_back(index);
  }
  return picked;
}

/// The control step at or before t_s.
int64_t step_at(const RolloutTrace& trace, double t_s) {
  int64_t k = 0;
  for (size_t i = 0; i < trace.steps.size(); ++i) {
    if (trace.steps[i].t_s <= t_s + 1e-9) k = static_cast<int64_t>(i);
  }
  return k;
}

cv::Mat rgb_to_bgr(const NdArray<uint8_t>& rgb) {
  cv::Mat image(static_cast<int>(rgb.dim(0)), static_cast<int>(rgb.dim(1)), CV_8UC3,
                const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

/// The picture's geometry: a left margin for the row titles, then `pw` pixels of time.
struct Layout {
  int left = 90, pw = 1100, top = 50, gap = 40;
  int h_cam = 96, h_sa = 60, h_mag = 120, h_strip = 100, h_prob = 120, h_band = 22;
  double duration_s = 1e-3;
  int height() const {
    return top + h_cam + 8 + h_sa + gap + h_mag + 2 * (h_strip + gap) + h_prob + gap +
           3 * (h_band + 10) + 90;
  }
  int x_of(double t_s) const {
    return left + static_cast<int>(std::lround(std::clamp(t_s / duration_s, 0.0, 1.0) * pw));
  }
};

void draw_title(cv::Mat& canvas, const RolloutTrace& trace, const Layout& l) {
  const bool success = trace.success;
  text(canvas,
       "Closed-loop rollout " + std::to_string(trace.index) + ": " +
           trace.episode.torque_condition + " torque, " +
           (success ? "task success" : "task failed") + ", " + std::to_string(trace.recoveries) +
           " recover" + (trace.recoveries == 1 ? "y" : "ies") + ", " +
           std::to_string(trace.false_alarms) + " false alarm" +
           (trace.false_alarms == 1 ? "" : "s"),
       {l.left, 24}, 0.58, success ? cv::Scalar(40, 130, 30) : cv::Scalar(30, 30, 190), 1);
}

/// Camera frames and the SA maps at the same instants, on one colour scale.
void draw_frames_and_sa(cv::Mat& canvas, const RolloutTrace& trace,
                        const signals::TactileEpisodeTransform& tr,
                        const signals::TactileTransformConfig& transform, const Layout& l) {
  const std::vector<size_t> picked = pick_frames(trace.frames);
  const int slot = picked.empty() ? l.pw : l.pw / static_cast<int>(picked.size());
  const int cam_w = std::min(slot - 8, l.h_cam * 4 / 3);
  double sa_lo = 1e300, sa_hi = -1e300;
  std::vector<signals::TactileStepOutput> sa(picked.size());
  for (size_t i = 0; i < picked.size(); ++i) {
    const int64_t k = std::min(step_at(trace, trace.frames[picked[i]].t_s), tr.num_steps() - 1);
    if (k >= 0) tr.step(k, sa[i]);
    double a, b;
    minmax(sa[i].sa_images.data.data(), sa[i].sa_images.data.size(), a, b);
    sa_lo = std::min(sa_lo, a);
    sa_hi = std::max(sa_hi, b);
  }
  text(canvas, "global camera", {l.left - 85, l.top + 12}, 0.36);
  text(canvas, "SA maps", {l.left - 88, l.top + l.h_cam + 30}, 0.34);
  const int sa_h = transform.sa_height, sa_w = transform.sa_width;
  for (size_t i = 0; i < picked.size(); ++i) {
    const CameraFrame& frame = trace.frames[picked[i]];
    const int x = l.left + static_cast<int>(i) * slot;
    blit(canvas, cv::Rect(x, l.top, cam_w, l.h_cam), rgb_to_bgr(frame.rgb));
    text(canvas, "t = " + fmt(frame.t_s, "%.1f") + " s", {x + 2, l.top + l.h_cam + 6 + l.h_sa + 14},
         0.36);
    if (sa[i].sa_images.data.empty()) continue;
    for (int64_t sensor = 0; sensor < sa[i].sa_images.dim(0); ++sensor) {
      const float* image = sa[i].sa_images.data.data() + sensor * sa_h * sa_w;
      blit(canvas,
           cv::Rect(x + static_cast<int>(sensor) * (l.h_sa + 4), l.top + l.h_cam + 6, l.h_sa,
                    l.h_sa),
           colorize(image, sa_h, sa_w, sa_lo, sa_hi, true));
    }
  }
}

/// The estimator: p(failure) raw and after the EMA.
void draw_failure_probability(cv::Mat& canvas, const RolloutTrace& trace, const cv::Rect& rp,
                              const Layout& l) {
  cv::rectangle(canvas, rp, kInk, 1);
  const auto y_of = [&](double p) {
    return rp.y + rp.height - static_cast<int>(std::lround(std::clamp(p, 0.0, 1.0) * rp.height));
  };
  std::vector<cv::Point> raw, smooth;
  for (const auto& s : trace.steps) {
    raw.emplace_back(l.x_of(s.t_s), y_of(s.probabilities[2]));
    smooth.emplace_back(l.x_of(s.t_s), y_of(s.smoothed[2]));
  }
  cv::polylines(canvas, raw, false, cv::Scalar(190, 190, 240), 1, cv::LINE_AA);
  cv::polylines(canvas, smooth, false, kAffordanceColors[2], 2, cv::LINE_AA);
  text(canvas, "p(failure)", {l.left - 85, rp.y + 12}, 0.38);
  text_aligned(canvas, "1", {l.left - 6, rp.y + 4}, 1, 0.36);
  text_aligned(canvas, "0", {l.left - 6, rp.y + rp.height - 4}, 1, 0.36);
  text(canvas, "light: estimator softmax, dark: after the EMA", {l.left + 5, rp.y + 14}, 0.38);
}

/// Bands from row `y`: confirmed z, ground truth and runtime mode, then the time axis and the
/// legend.
void draw_bands(cv::Mat& canvas, const RolloutTrace& trace, int y, const Layout& l) {
  std::vector<uint8_t> z, truth, mode;
  for (const auto& s : trace.steps) {
    z.push_back(s.z);
    truth.push_back(s.label);
    mode.push_back(s.mode);
  }
  const double rate = trace.episode.control_rate_hz;
  const cv::Rect rz(l.left, y, l.pw, l.h_band);
  draw_affordance_band(canvas, rz, z, rate, l.duration_s, false);
  text(canvas, "z (filtered)", {l.left - 88, rz.y + 15}, 0.36);
  const cv::Rect rt(l.left, y + l.h_band + 10, l.pw, l.h_band);
  draw_affordance_band(canvas, rt, truth, rate, l.duration_s, false);
  text(canvas, "truth", {l.left - 88, rt.y + 15}, 0.36);
  const cv::Rect rm(l.left, y + 2 * (l.h_band + 10), l.pw, l.h_band);
  for (size_t t = 0; t < mode.size(); ++t) {
    const int x0 = l.x_of(static_cast<double>(t) / rate);
    const int x1 = std::max(l.x_of(static_cast<double>(t + 1) / rate), x0 + 1);
    cv::rectangle(canvas, cv::Rect(x0, rm.y, x1 - x0, rm.height),
                  kModeColors[std::min<int>(mode[t], 2)], cv::FILLED);
  }
  cv::rectangle(canvas, rm, kInk, 1);
  text(canvas, "mode", {l.left - 88, rm.y + 15}, 0.36);
  time_axis(canvas, rm, 0.0, l.duration_s, 10);
  text(canvas, "time (s)", {l.left + l.pw - 60, rm.y + rm.height + 30}, 0.4);

  const int ly = rm.y + rm.height + 44;
  for (int i = 0; i < kNumAffordances; ++i) {
    cv::rectangle(canvas, cv::Rect(l.left + 10 + 140 * i, ly, 14, 14), kAffordanceColors[i],
                  cv::FILLED);
    text(canvas, affordance_name(i), {l.left + 30 + 140 * i, ly + 12}, 0.4);
  }
  for (int i = 0; i < 3; ++i) {
    const int x = l.left + 470 + 200 * i;
    cv::rectangle(canvas, cv::Rect(x, ly, 14, 14), kModeColors[i], cv::FILLED);
    text(canvas, runtime::mode_name(static_cast<runtime::Mode>(i)), {x + 20, ly + 12}, 0.4);
  }
}

}  // namespace

void render_rollout_timeline(const RolloutTrace& trace,
                             const signals::TactileTransformConfig& transform,
                             const std::string& path) {
  Layout l;
  l.duration_s = std::max(trace.duration_s, 1e-3);
  cv::Mat canvas(l.height(), l.left + l.pw + 130, CV_8UC3, kWhite);
  draw_title(canvas, trace, l);
  const signals::TactileEpisodeTransform tr(trace.episode, transform);
  draw_frames_and_sa(canvas, trace, tr, transform, l);
  int y = l.top + l.h_cam + 8 + l.h_sa + l.gap;
  draw_magnitudes(canvas, cv::Rect(l.left, y, l.pw, l.h_mag), trace.episode, l.duration_s);
  y += l.h_mag + l.gap;
  for (int band = 0; band < 2; ++band) {
    draw_scalogram_strip(canvas, cv::Rect(l.left, y, l.pw, l.h_strip), tr, 0, band, l.duration_s,
                         l.left + l.pw + 20);
    y += l.h_strip + l.gap;
  }
  draw_failure_probability(canvas, trace, cv::Rect(l.left, y, l.pw, l.h_prob), l);
  draw_bands(canvas, trace, y + l.h_prob + l.gap, l);
  save_png(path, canvas);
}

}  // namespace craft::rollout

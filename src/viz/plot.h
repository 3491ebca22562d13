#pragma once
// Drawing for the pictures CRAFT writes (transform pages, rollout timelines): OpenCV
// primitives with axes and colour bars, and the tactile panels both pictures share. Internal:
// only .cpp files that render include it.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "domain/episode.h"
#include "signals/tactile.h"

namespace craft::viz {

extern const cv::Scalar kInk;
extern const cv::Scalar kGrid;
extern const cv::Scalar kWhite;
/// Colours of no-contact, success and failure.
extern const cv::Scalar kAffordanceColors[kNumAffordances];

std::string fmt(double v, const char* spec = "%.3g");
void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.42,
          const cv::Scalar& color = kInk, int thickness = 1);
/// Width in pixels of `s` drawn by text() at `scale`.
int text_width(const std::string& s, double scale = 0.42);
/// Text whose right edge (align 1) or centre (align 0) is at `at`.
void text_aligned(cv::Mat& img, const std::string& s, cv::Point at, int align, double scale = 0.42);
/// data [h, w] -> BGR [h, w] (viridis), row 0 drawn at the bottom when `flip` (frequency / y).
cv::Mat colorize(const float* data, int h, int w, double vmin, double vmax, bool flip);
/// Nearest-neighbour resize of `image` into r, with a frame.
void blit(cv::Mat& canvas, const cv::Rect& r, const cv::Mat& image);
void colorbar(cv::Mat& canvas, const cv::Rect& r, double vmin, double vmax,
              const std::string& label);
/// Range of data [n]; hi > lo always.
void minmax(const float* data, size_t n, double& lo, double& hi);
/// Frequency ticks on the left of a log-frequency panel whose rows span [lo, hi] Hz.
void frequency_axis(cv::Mat& canvas, const cv::Rect& r, double lo, double hi);
/// Time ticks below a panel spanning [t0, t1] s.
void time_axis(cv::Mat& canvas, const cv::Rect& r, double t0, double t1, int ticks = 5);
/// PNG, written atomically.
void save_png(const std::string& path, const cv::Mat& image);

/// Every taxel's field magnitude of `episode` over [0, duration_s], in r.
void draw_magnitudes(cv::Mat& canvas, const cv::Rect& r, const Episode& episode, double duration_s);
/// One RA channel group's band (0 = RA1, 1 = RA2) as every frame of the transform at its time span,
/// with frequency ticks and a colour bar at colorbar_x.
void draw_scalogram_strip(cv::Mat& canvas, const cv::Rect& r,
                          const signals::TactileEpisodeTransform& transform, int group, int band,
                          double duration_s, int colorbar_x);
/// Per-step affordance codes [T] at control_rate_hz as coloured spans, with a legend below when
/// `legend`.
void draw_affordance_band(cv::Mat& canvas, const cv::Rect& r, const std::vector<uint8_t>& codes,
                          double control_rate_hz, double duration_s, bool legend);

}  // namespace craft::viz

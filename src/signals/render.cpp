#include "signals/render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/npy.h"
#include "signals/cwt.h"

namespace craft::signals {

namespace {

const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kGrid(200, 200, 200);
constexpr int kColormap = cv::COLORMAP_VIRIDIS;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string fmt(double v, const char* spec = "%.3g") {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, spec, v);
  return buffer;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.42,
          const cv::Scalar& color = kInk, int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, color, thickness, cv::LINE_AA);
}

/// Text whose right edge (align 1) or centre (align 0) is at `at`.
void text_aligned(cv::Mat& img, const std::string& s, cv::Point at, int align,
                  double scale = 0.42) {
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  const int dx = align == 1 ? size.width : size.width / 2;
  text(img, s, {at.x - dx, at.y + size.height / 2}, scale);
}

/// data [h, w] -> BGR [h, w], row 0 drawn at the bottom when `flip` (frequency / y axes).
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

/// Frequency ticks on the left of a log-frequency panel whose rows span [lo, hi] Hz.
void frequency_axis(cv::Mat& canvas, const cv::Rect& r, double lo, double hi) {
  for (double f : {5.0, 10.0, 20.0, 50.0, 100.0, 150.0, 200.0}) {
    if (f < lo * 0.999 || f > hi * 1.001) continue;
    const double u = std::log(f / lo) / std::log(hi / lo);
    const int y = r.y + r.height - static_cast<int>(std::lround(u * r.height));
    cv::line(canvas, {r.x - 4, y}, {r.x, y}, kInk);
    text_aligned(canvas, fmt(f, "%g"), {r.x - 6, y}, 1, 0.38);
  }
}

/// Time ticks below a panel spanning [t0, t1] s.
void time_axis(cv::Mat& canvas, const cv::Rect& r, double t0, double t1, int ticks = 5) {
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

const char* kSensorNames[2] = {"left sensor", "right sensor"};
const char* kBandNames[2] = {"RA1", "RA2"};

int64_t pick_step(const TactileEpisodeTransform& tr) {
  int64_t best = 0;
  double best_energy = -1;
  TactileStepOutput out;
  for (int64_t t = 0; t < tr.num_steps(); ++t) {
    tr.step(t, out);
    const int64_t l = out.bandpassed.dim(2);
    double e = 0;
    for (int sensor = 0; sensor < 2; ++sensor) {
      const float* ra1 = out.bandpassed.data.data() + (sensor * 2 + 0) * l;
      for (int64_t i = 0; i < l; ++i) e += static_cast<double>(ra1[i]) * ra1[i];
    }
    if (e > best_energy) {
      best_energy = e;
      best = t;
    }
  }
  return best;
}

void render_sa(const TactileStepOutput& out, const TactileTransformConfig& c,
               const NdArray<float>& layout, double time_s, const std::string& path) {
  const int panel = 300, top = 50, left = 60, gap = 70;
  cv::Mat canvas(top + panel + 60, left + 2 * panel + gap + 110, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  const int h = c.sa_height, w = c.sa_width;
  double lo, hi;
  minmax(out.sa_images.data.data(), out.sa_images.data.size(), lo, hi);
  text(canvas, "SA pressure images (KDE), t = " + fmt(time_s, "%.2f") + " s", {left, 22}, 0.55);
  const auto& e = c.sa_extent_mm;
  for (int sensor = 0; sensor < 2; ++sensor) {
    const cv::Rect r(left + sensor * (panel + gap), top, panel, panel);
    blit(canvas, r, colorize(out.sa_images.data.data() + sensor * h * w, h, w, lo, hi, true));
    text(canvas, kSensorNames[sensor], {r.x, r.y - 8}, 0.45);
    for (int m = 0; m < 5; ++m) {
      const double px = layout.data[static_cast<size_t>(2 * m)];
      const double py = layout.data[static_cast<size_t>(2 * m + 1)];
      const int x = r.x + static_cast<int>((px - e[0]) / (e[1] - e[0]) * r.width);
      const int y = r.y + r.height - static_cast<int>((py - e[2]) / (e[3] - e[2]) * r.height);
      cv::circle(canvas, {x, y}, 4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    for (int i = 0; i <= 4; ++i) {
      const double xv = e[0] + (e[1] - e[0]) * i / 4, yv = e[2] + (e[3] - e[2]) * i / 4;
      const int x = r.x + r.width * i / 4, y = r.y + r.height - r.height * i / 4;
      cv::line(canvas, {x, r.y + r.height}, {x, r.y + r.height + 4}, kInk);
      text_aligned(canvas, fmt(xv, "%g"), {x, r.y + r.height + 14}, 0, 0.36);
      cv::line(canvas, {r.x - 4, y}, {r.x, y}, kInk);
      text_aligned(canvas, fmt(yv, "%g"), {r.x - 6, y}, 1, 0.36);
    }
    text(canvas, "x (mm)", {r.x + r.width / 2 - 20, r.y + r.height + 34}, 0.4);
    text(canvas, "y (mm)", {r.x - 55, r.y - 8}, 0.36);
  }
  colorbar(canvas, {left + 2 * panel + gap + 20, top, 18, panel}, lo, hi, "uT/mm^2");
  save_png(path, canvas);
}

void render_ra(const TactileStepOutput& out, const TactileTransformConfig& c, int64_t completed,
               const std::string& path) {
  const int k = c.num_frames, f = c.image_height, w = c.image_width;
  const int pw = 480, ph = 200, left = 70, top = 60, gapx = 90, gapy = 70;
  cv::Mat canvas(top + 2 * ph + gapy + 50, left + 2 * pw + gapx + 110, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  double lo, hi;
  minmax(out.scalograms.data.data(), out.scalograms.data.size(), lo, hi);
  text(canvas,
       "RA scalograms (estimator input): " + std::to_string(k) + " frames of " +
           std::to_string(c.frame_samples()) + " samples, log1p|W| normalised (" + c.normalization +
           ")",
       {left, 24}, 0.5);
  const double rate = c.tactile_rate_hz;
  const double t_end =
      static_cast<double>(c.frame_samples() + (completed - 1) * c.frame_hop_samples()) / rate;
  const double t_start =
      t_end - static_cast<double>(c.frame_samples() + (k - 1) * c.frame_hop_samples()) / rate;
  for (int sensor = 0; sensor < 2; ++sensor) {
    for (int band = 0; band < 2; ++band) {
      const cv::Rect r(left + band * (pw + gapx), top + sensor * (ph + gapy), pw, ph);
      // The k frames side by side, oldest left.
      cv::Mat strip(f, k * w, CV_32F);
      for (int slot = 0; slot < k; ++slot) {
        const float* src = out.scalograms.data.data() + ((sensor * 2 + band) * k + slot) * f * w;
        cv::Mat(f, w, CV_32F, const_cast<float*>(src)).copyTo(strip(cv::Rect(slot * w, 0, w, f)));
      }
      blit(canvas, r, colorize(strip.ptr<float>(), f, k * w, lo, hi, true));
      for (int slot = 1; slot < k; ++slot) {
        const int x = r.x + r.width * slot / k;
        cv::line(canvas, {x, r.y}, {x, r.y + r.height}, cv::Scalar(255, 255, 255), 1);
      }
      const double flo = band == 0 ? c.ra1_low_hz : c.ra2_low_hz;
      const double fhi = band == 0 ? c.ra1_high_hz : c.ra2_high_hz;
      frequency_axis(canvas, r, flo, fhi);
      time_axis(canvas, r, t_start, t_end, k);
      text(canvas,
           std::string(kSensorNames[sensor]) + " " + kBandNames[band] + " (" + fmt(flo, "%g") +
               "-" + fmt(fhi, "%g") + " Hz)",
           {r.x, r.y - 8}, 0.45);
      text(canvas, "f (Hz)", {r.x - 66, r.y - 8}, 0.38);
      text(canvas, "time (s)", {r.x + r.width / 2 - 25, r.y + r.height + 32}, 0.38);
    }
  }
  colorbar(canvas, {left + 2 * pw + gapx + 20, top, 18, 2 * ph + gapy}, lo, hi, "value");
  save_png(path, canvas);
}

void render_timeline(const Episode& ep, const TactileEpisodeTransform& tr,
                     const TactileTransformConfig& c, int64_t step, const std::string& path) {
  const int left = 80, pw = 1100, top = 40, gap = 46;
  const int h_mag = 170, h_strip = 130, h_lab = 30;
  const int height = top + h_mag + 2 * (h_strip + gap) + gap + h_lab + 70;
  cv::Mat canvas(height, left + pw + 110, CV_8UC3, cv::Scalar(255, 255, 255));
  const double rate = c.tactile_rate_hz;
  const int64_t n = ep.num_tactile_samples();
  const double duration = std::max(static_cast<double>(n) / rate, ep.duration_s());
  auto x_of = [&](double t) { return left + static_cast<int>(std::lround(t / duration * pw)); };
  text(canvas, "Episode timeline: tactile magnitudes, left-sensor RA1/RA2 frames, labels",
       {left, 22}, 0.55);

  // Tactile magnitudes.
  const cv::Rect rm(left, top, pw, h_mag);
  cv::rectangle(canvas, rm, kInk, 1);
  double lo, hi;
  minmax(ep.tactile.data.data(), ep.tactile.data.size(), lo, hi);
  for (int ch = 0; ch < 10; ++ch) {
    const cv::Scalar color = ch < 5 ? cv::Scalar(180 - 25 * ch, 90 + 10 * ch, 20)
                                    : cv::Scalar(20, 90 + 15 * (ch - 5), 230 - 20 * (ch - 5));
    std::vector<cv::Point> points;
    for (int px = 0; px < pw; ++px) {
      const auto i =
          std::min<int64_t>(n - 1, static_cast<int64_t>(px * static_cast<double>(n) / pw));
      const double v = ep.tactile.data[static_cast<size_t>(i * 10 + ch)];
      points.emplace_back(
          left + px,
          rm.y + rm.height - static_cast<int>((v - lo) / (hi - lo) * (rm.height - 4)) - 2);
    }
    cv::polylines(canvas, points, false, color, 1, cv::LINE_AA);
  }
  text(canvas, "|B| (uT)", {left - 75, rm.y - 6}, 0.38);
  text_aligned(canvas, fmt(hi), {left - 6, rm.y + 4}, 1, 0.36);
  text_aligned(canvas, fmt(lo), {left - 6, rm.y + rm.height - 4}, 1, 0.36);
  text(canvas, "blue: left sensor, orange: right sensor (5 magnetometers each)",
       {left + 5, rm.y + 14}, 0.38);

  // Scalogram strips (left sensor), frames at their time spans.
  const int f = c.image_height, w = c.image_width;
  for (int band = 0; band < 2; ++band) {
    const cv::Rect rs(left, top + h_mag + gap + band * (h_strip + gap), pw, h_strip);
    cv::rectangle(canvas, rs, kGrid, cv::FILLED);
    double flo = 1e300, fhi = -1e300;
    std::vector<NdArray<float>> frames;
    for (int64_t i = 0; i < tr.num_frames(); ++i) {
      frames.push_back(tr.frame(i));
      double a, b;
      minmax(frames.back().data.data() + band * f * w, static_cast<size_t>(f * w), a, b);
      flo = std::min(flo, a);
      fhi = std::max(fhi, b);
    }
    for (int64_t i = 0; i < tr.num_frames(); ++i) {
      const double t1 = static_cast<double>(tr.frame_end_sample(i)) / rate;
      const double t0 = t1 - static_cast<double>(c.frame_samples()) / rate;
      const int x0 = x_of(t0), x1 = std::max(x_of(t1), x0 + 1);
      const cv::Mat img =
          colorize(frames[static_cast<size_t>(i)].data.data() + band * f * w, f, w, flo, fhi, true);
      cv::Mat resized;
      cv::resize(img, resized, {x1 - x0, h_strip}, 0, 0, cv::INTER_AREA);
      resized.copyTo(canvas(cv::Rect(x0, rs.y, x1 - x0, h_strip)));
    }
    cv::rectangle(canvas, rs, kInk, 1);
    const double blo = band == 0 ? c.ra1_low_hz : c.ra2_low_hz;
    const double bhi = band == 0 ? c.ra1_high_hz : c.ra2_high_hz;
    frequency_axis(canvas, rs, blo, bhi);
    text(canvas, std::string("left sensor ") + kBandNames[band] + ", f (Hz)", {rs.x, rs.y - 6},
         0.42);
    if (tr.num_frames() > 0) colorbar(canvas, {left + pw + 20, rs.y, 14, h_strip}, flo, fhi, "");
  }

  // Labels.
  const cv::Rect rl(left, top + h_mag + 2 * (h_strip + gap) + gap - 10, pw, h_lab);
  const cv::Scalar label_colors[3] = {cv::Scalar(170, 170, 170), cv::Scalar(80, 175, 60),
                                      cv::Scalar(60, 60, 220)};
  for (size_t t = 0; t < ep.labels.size(); ++t) {
    const int x0 = x_of(static_cast<double>(t) / ep.control_rate_hz);
    const int x1 = std::max(x_of(static_cast<double>(t + 1) / ep.control_rate_hz), x0 + 1);
    cv::rectangle(canvas, cv::Rect(x0, rl.y, x1 - x0, rl.height),
                  label_colors[std::min<int>(ep.labels[t], 2)], cv::FILLED);
  }
  cv::rectangle(canvas, rl, kInk, 1);
  text(canvas, "label", {left - 60, rl.y + 20}, 0.4);
  for (int i = 0; i < 3; ++i) {
    cv::rectangle(canvas, cv::Rect(left + 10 + 150 * i, rl.y + rl.height + 30, 14, 14),
                  label_colors[i], cv::FILLED);
    text(canvas, affordance_name(i), {left + 30 + 150 * i, rl.y + rl.height + 42}, 0.42);
  }
  time_axis(canvas, rl, 0.0, duration, 10);
  text(canvas, "time (s)", {left + pw - 60, rl.y + rl.height + 42}, 0.4);

  // The rendered step.
  const double ts = static_cast<double>(tactile_step_ends(ep)[static_cast<size_t>(step)]) / rate;
  for (int y = top; y < rl.y + rl.height; y += 8) {
    cv::line(canvas, {x_of(ts), y}, {x_of(ts), y + 4}, cv::Scalar(0, 0, 255), 1);
  }
  text(canvas, "step " + std::to_string(step), {x_of(ts) + 4, rl.y - 4}, 0.4,
       cv::Scalar(0, 0, 255));
  save_png(path, canvas);
}

}  // namespace

TransformRenderReport render_transform(const Episode& episode, const TactileTransformConfig& config,
                                       const std::string& out_dir, int64_t step) {
  const TactileEpisodeTransform tr(episode, config);
  const TactileTransformConfig& c = tr.config();
  if (step >= tr.num_steps()) {
    throw Error("craft transform: --step: expected 0.." + std::to_string(tr.num_steps() - 1) +
                " (the episode's control steps), found " + std::to_string(step));
  }
  TransformRenderReport report;
  report.step = step < 0 ? pick_step(tr) : step;
  make_dirs(out_dir);
  const std::string base = out_dir + "/step" + std::to_string(report.step);
  const TactileStepOutput out = tr.step(report.step);
  const auto ends = tactile_step_ends(episode);
  const int64_t seen = ends[static_cast<size_t>(report.step)];
  const int64_t completed =
      seen >= c.frame_samples() ? (seen - c.frame_samples()) / c.frame_hop_samples() + 1 : 0;

  auto add = [&](const std::string& path) { report.files.push_back(path); };
  render_sa(out, c, tactile_layout_for(episode, c), static_cast<double>(seen) / c.tactile_rate_hz,
            base + "_sa.png");
  add(base + "_sa.png");
  render_ra(out, c, completed, base + "_ra.png");
  add(base + "_ra.png");
  render_timeline(episode, tr, c, report.step, out_dir + "/timeline.png");
  add(out_dir + "/timeline.png");

  write_npy(base + "_scalograms.npy", out.scalograms);
  add(base + "_scalograms.npy");
  write_npy(base + "_bandpassed.npy", out.bandpassed);
  add(base + "_bandpassed.npy");
  write_npy(base + "_sa.npy", out.sa_images);
  add(base + "_sa.npy");
  for (int band = 0; band < 2; ++band) {
    CwtSpec spec{c.tactile_rate_hz, band == 0 ? c.ra1_low_hz : c.ra2_low_hz,
                 band == 0 ? c.ra1_high_hz : c.ra2_high_hz, c.num_scales, c.omega0};
    NdArray<double> f({c.num_scales});
    f.data = cwt_frequencies_hz(spec);
    const std::string path = out_dir + (band == 0 ? "/ra1_freqs_hz.npy" : "/ra2_freqs_hz.npy");
    write_npy(path, f);
    add(path);
  }
  NdArray<float> frames({tr.num_frames(), 2, 2, c.image_height, c.image_width});
  for (int64_t i = 0; i < tr.num_frames(); ++i) {
    const auto one = tr.frame(i);
    std::copy(one.data.begin(), one.data.end(),
              frames.data.begin() + i * static_cast<int64_t>(one.data.size()));
  }
  write_npy(out_dir + "/timeline_frames.npy", frames);
  add(out_dir + "/timeline_frames.npy");
  return report;
}

}  // namespace craft::signals

#include "viz/transform_render.h"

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
#include "viz/plot.h"

namespace craft::viz {

namespace {

using signals::CwtSpec;
using signals::TactileEpisodeTransform;
using signals::TactileStepOutput;
using signals::TactileTransformConfig;

const char* kBandNames[2] = {"RA1", "RA2"};

int64_t pick_step(const TactileEpisodeTransform& tr) {
  int64_t best = 0;
  double best_energy = -1;
  TactileStepOutput out;
  for (int64_t t = 0; t < tr.num_steps(); ++t) {
    tr.step(t, out);
    const int64_t l = out.bandpassed.dim(2);
    double e = 0;
    for (int64_t group = 0; group < out.bandpassed.dim(0); ++group) {
      const float* ra1 = out.bandpassed.data.data() + (group * 2 + 0) * l;
      for (int64_t i = 0; i < l; ++i) e += static_cast<double>(ra1[i]) * ra1[i];
    }
    if (e > best_energy) {
      best_energy = e;
      best = t;
    }
  }
  return best;
}

/// One panel per SA image, with its taxels marked; layout [S, M, 2].
void render_sa(const TactileStepOutput& out, const TactileTransformConfig& c,
               const TactileGeometry& g, double time_s, const std::string& path) {
  const int panel = 300, top = 50, left = 60, gap = 70;
  const auto images = static_cast<int>(out.sa_images.dim(0));
  const int panels_width = images * panel + (images - 1) * gap;
  cv::Mat canvas(top + panel + 60, left + panels_width + 110, CV_8UC3, cv::Scalar(255, 255, 255));
  const int h = c.sa_height, w = c.sa_width;
  const NdArray<float> layout = signals::sa_layout_mm(g, c);
  const std::vector<std::string> names = c.sa_image_names(g);
  double lo, hi;
  minmax(out.sa_images.data.data(), out.sa_images.data.size(), lo, hi);
  text(canvas, "SA pressure images (KDE), t = " + fmt(time_s, "%.2f") + " s", {left, 22}, 0.55);
  const auto& e = c.sa_extent_mm;
  for (int image = 0; image < images; ++image) {
    const cv::Rect r(left + image * (panel + gap), top, panel, panel);
    blit(canvas, r, colorize(out.sa_images.data.data() + image * h * w, h, w, lo, hi, true));
    text(canvas, names[static_cast<size_t>(image)], {r.x, r.y - 8}, 0.45);
    // A pooled image shows every sensor's taxels.
    const int64_t first = images == 1 ? 0 : image, last = images == 1 ? g.sensors : image + 1;
    for (int64_t t = first * g.taxels; t < last * g.taxels; ++t) {
      const double px = layout.data[static_cast<size_t>(2 * t)];
      const double py = layout.data[static_cast<size_t>(2 * t + 1)];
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
  colorbar(canvas, {left + panels_width + 20, top, 18, panel}, lo, hi, "uT/mm^2");
  save_png(path, canvas);
}

/// One row per RA channel group, RA1 left and RA2 right, the k frames side by side.
void render_ra(const TactileStepOutput& out, const TactileTransformConfig& c,
               const std::vector<std::string>& groups, int64_t completed, const std::string& path) {
  const int k = c.num_frames, f = c.image_height, w = c.image_width;
  const int pw = 480, ph = 200, left = 70, top = 60, gapx = 90, gapy = 70;
  const auto rows = static_cast<int>(groups.size());
  const int rows_height = rows * ph + (rows - 1) * gapy;
  cv::Mat canvas(top + rows_height + 50, left + 2 * pw + gapx + 110, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  double lo, hi;
  minmax(out.scalograms.data.data(), out.scalograms.data.size(), lo, hi);
  text(canvas,
       "RA scalograms (estimator input): " + std::to_string(k) + " frames of " +
           std::to_string(c.frame_samples()) + " samples, log1p|W| normalised (" +
           enum_name(c.normalization) + ")",
       {left, 24}, 0.5);
  const double rate = c.tactile_rate_hz;
  const double t_end =
      static_cast<double>(c.frame_samples() + (completed - 1) * c.frame_hop_samples()) / rate;
  const double t_start =
      t_end - static_cast<double>(c.frame_samples() + (k - 1) * c.frame_hop_samples()) / rate;
  for (int group = 0; group < rows; ++group) {
    for (int band = 0; band < 2; ++band) {
      const cv::Rect r(left + band * (pw + gapx), top + group * (ph + gapy), pw, ph);
      cv::Mat strip(f, k * w, CV_32F);
      for (int slot = 0; slot < k; ++slot) {
        const float* src = out.scalograms.data.data() + ((group * 2 + band) * k + slot) * f * w;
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
           groups[static_cast<size_t>(group)] + " " + kBandNames[band] + " (" + fmt(flo, "%g") +
               "-" + fmt(fhi, "%g") + " Hz)",
           {r.x, r.y - 8}, 0.45);
      text(canvas, "f (Hz)", {r.x - 66, r.y - 8}, 0.38);
      text(canvas, "time (s)", {r.x + r.width / 2 - 25, r.y + r.height + 32}, 0.38);
    }
  }
  colorbar(canvas, {left + 2 * pw + gapx + 20, top, 18, rows_height}, lo, hi, "value");
  save_png(path, canvas);
}

void render_timeline(const Episode& ep, const TactileEpisodeTransform& tr,
                     const TactileTransformConfig& c, int64_t step, const std::string& path) {
  const int left = 80, pw = 1100, top = 40, gap = 46;
  const int h_mag = 170, h_strip = 130, h_lab = 30;
  const int height = top + h_mag + 2 * (h_strip + gap) + gap + h_lab + 70;
  cv::Mat canvas(height, left + pw + 110, CV_8UC3, kWhite);
  const double rate = c.tactile_rate_hz;
  const int64_t n = ep.num_tactile_samples();
  const double duration = std::max(static_cast<double>(n) / rate, ep.duration_s());
  auto x_of = [&](double t) { return left + static_cast<int>(std::lround(t / duration * pw)); };
  text(canvas, "Episode timeline: tactile magnitudes, the first RA group's RA1/RA2 frames, labels",
       {left, 22}, 0.55);
  draw_magnitudes(canvas, cv::Rect(left, top, pw, h_mag), ep, duration);
  for (int band = 0; band < 2; ++band) {
    const cv::Rect rs(left, top + h_mag + gap + band * (h_strip + gap), pw, h_strip);
    draw_scalogram_strip(canvas, rs, tr, 0, band, duration, left + pw + 20);
  }
  const cv::Rect rl(left, top + h_mag + 2 * (h_strip + gap) + gap - 10, pw, h_lab);
  draw_affordance_band(canvas, rl, ep.labels, ep.control_rate_hz, duration, true);
  text(canvas, "label", {left - 60, rl.y + 20}, 0.4);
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

TransformRenderReport render_transform(const Episode& episode,
                                       const signals::TactileTransformConfig& config,
                                       const std::string& out_dir, int64_t step,
                                       const std::string& source) {
  const TactileEpisodeTransform tr(episode, config, source);
  const TactileTransformConfig& c = tr.config();
  if (step >= tr.num_steps()) {
    throw OptionFailure("step", "expected 0.." + std::to_string(tr.num_steps() - 1) +
                                    " (the episode's control steps), found " +
                                    std::to_string(step));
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
  render_sa(out, c, tr.geometry(), static_cast<double>(seen) / c.tactile_rate_hz, base + "_sa.png");
  add(base + "_sa.png");
  render_ra(out, c, c.ra_group_names(tr.geometry()), completed, base + "_ra.png");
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
    f.data = signals::cwt_frequencies_hz(spec);
    const std::string path = out_dir + (band == 0 ? "/ra1_freqs_hz.npy" : "/ra2_freqs_hz.npy");
    write_npy(path, f);
    add(path);
  }
  // [frames, G, 2, F, W]: every completed frame of every RA group.
  NdArray<float> frames(
      {tr.num_frames(), c.ra_groups(tr.geometry()), 2, c.image_height, c.image_width});
  CRAFT_DEMAND(
      tr.num_frames() == 0 ||
          tr.frame(0).data.size() * static_cast<size_t>(tr.num_frames()) == frames.data.size(),
      "render_transform: frames of the transform's RA groups");
  for (int64_t i = 0; i < tr.num_frames(); ++i) {
    const auto one = tr.frame(i);
    std::copy(one.data.begin(), one.data.end(),
              frames.data.begin() + i * static_cast<int64_t>(one.data.size()));
  }
  write_npy(out_dir + "/timeline_frames.npy", frames);
  add(out_dir + "/timeline_frames.npy");
  return report;
}

}  // namespace craft::viz

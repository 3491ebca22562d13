// craft signal cwt|bandpass|kde: the transforms of src/signals on a user's own .npy signals.

#include <cstdio>
#include <memory>

#include "cli.h"
#include "core/error.h"
#include "core/npy.h"
#include "core/text.h"
#include "signals/butterworth.h"
#include "signals/cwt.h"
#include "signals/kde.h"

namespace craft::cli {

namespace {

/// "32x48" -> {32, 48}.
std::pair<int64_t, int64_t> parse_grid(const std::string& text) {
  const auto parts = split(text, 'x');
  try {
    if (parts.size() == 2) {
      size_t used_h = 0, used_w = 0;
      const int64_t h = std::stoll(parts[0], &used_h);
      const int64_t w = std::stoll(parts[1], &used_w);
      if (used_h == parts[0].size() && used_w == parts[1].size() && h > 0 && w > 0) return {h, w};
    }
  } catch (const std::exception&) {
  }
  throw UsageError("--grid: expected HxW with positive integers (e.g. 32x32), found '" + text +
                   "'");
}

/// "xmin,xmax,ymin,ymax" -> 4 numbers.
std::vector<double> parse_extent(const std::string& text) {
  const auto parts = split(text, ',');
  std::vector<double> values;
  try {
    for (const auto& p : parts) {
      size_t used = 0;
      values.push_back(std::stod(p, &used));
      if (used != p.size()) values.clear();
    }
  } catch (const std::exception&) {
    values.clear();
  }
  if (values.size() != 4 || parts.size() != 4) {
    throw UsageError("--extent: expected xmin,xmax,ymin,ymax in mm (4 numbers), found '" + text +
                     "'");
  }
  return values;
}

/// Error "<path>: expected finite values, found <v> at flat index <i>": one NaN would spread over
/// a whole scalogram row or filter output.
void require_finite(const NdArray<float>& a, const std::string& path) {
  const int64_t i = first_non_finite(a.data.data(), a.size());
  if (i >= 0) {
    throw Error(path + ": expected finite values, found " +
                number_text(a.data[static_cast<size_t>(i)]) + " at flat index " +
                std::to_string(i));
  }
}

// The CWT's and the KDE's defaults are their specs' (signals/cwt.h, signals/kde.h).
struct SignalArgs {
  signals::CwtSpec cwt;
  signals::KdeGrid kde;
  std::string input, out, freqs_out, positions, values, mode = "causal";
  std::string grid = std::to_string(kde.height) + "x" + std::to_string(kde.width);
  std::string extent = number_text(kde.xmin_mm) + "," + number_text(kde.xmax_mm) + "," +
                       number_text(kde.ymin_mm) + "," + number_text(kde.ymax_mm);
  double fs = 0, low = 5, high = 150;
  int order = 4;
};

int run_cwt(const SignalArgs& a) {
  const signals::CwtSpec& spec = a.cwt;
  spec.validate("craft signal cwt");
  const NdArray<float> x = read_npy_float(a.input);
  if (x.rank() != 1 && x.rank() != 2) {
    throw Error(a.input + ": shape: expected [N] or [B, N], found " + shape_string(x.shape));
  }
  require_finite(x, a.input);
  write_npy(a.out, signals::cwt_magnitude(x, spec));
  if (!a.freqs_out.empty()) {
    NdArray<double> f({spec.num_scales});
    f.data = signals::cwt_frequencies_hz(spec);
    write_npy(a.freqs_out, f);
  }
  return 0;
}

int run_bandpass(const SignalArgs& a) {
  const signals::FilterMode mode = signals::parse_filter_mode(a.mode, "--mode");
  const signals::Sos sos =
      signals::butter_bandpass(a.order, a.low, a.high, a.fs, "craft signal bandpass");
  const NdArray<float> x = read_npy_float(a.input);
  if (x.rank() != 1 && x.rank() != 2) {
    throw Error(a.input + ": shape: expected [N] or [B, N], found " + shape_string(x.shape));
  }
  require_finite(x, a.input);
  write_npy(a.out, signals::bandpass(x, sos, mode));
  return 0;
}

int run_kde(const SignalArgs& a) {
  const auto [h, w] = parse_grid(a.grid);
  const auto extent = parse_extent(a.extent);
  signals::KdeGrid grid{h, w, extent[0], extent[1], extent[2], extent[3], a.kde.sigma_mm};
  grid.validate("craft signal kde");
  const NdArray<float> p = read_npy_float(a.positions);
  if (p.rank() != 2 || p.dim(1) != 2) {
    throw Error(a.positions + ": shape: expected [M, 2] (x, y), found " + shape_string(p.shape));
  }
  const NdArray<float> v = read_npy_float(a.values);
  if ((v.rank() != 1 && v.rank() != 2) || v.shape.back() != p.dim(0)) {
    throw Error(a.values + ": shape: expected [" + std::to_string(p.dim(0)) + "] or [B, " +
                std::to_string(p.dim(0)) + "] (M from --positions), found " +
                shape_string(v.shape));
  }
  require_finite(p, a.positions);
  require_finite(v, a.values);
  write_npy(a.out, signals::kde_images(p, v, grid));
  return 0;
}

}  // namespace

void register_signal(CLI::App& root, CommandTable& table) {
  auto a = std::make_shared<SignalArgs>();
  CLI::App* app = root.add_subcommand(
      "signal", "Run the CWT, Butterworth band-pass or KDE image on your own .npy signals");
  app->require_subcommand(1);

  CLI::App* cwt = app->add_subcommand(
      "cwt",
      "Complex Morlet CWT magnitude |W|: X [N] or [B, N] -> float32 [S, N] or [B, S, N], "
      "rows = log-spaced frequencies fmin..fmax ascending");
  cwt->add_option("--input", a->input, "input .npy (float32/float64, [N] or [B, N])")->required();
  cwt->add_option("--out", a->out, "output .npy (float32)")->required();
  cwt->add_option("--fs", a->cwt.fs_hz, "sampling rate, Hz")->required();
  cwt->add_option("--fmin", a->cwt.fmin_hz, "lowest frequency, Hz")->capture_default_str();
  cwt->add_option("--fmax", a->cwt.fmax_hz, "highest frequency, Hz (< fs/2)")
      ->capture_default_str();
  cwt->add_option("--scales", a->cwt.num_scales, "number of scales (rows)")->capture_default_str();
  cwt->add_option("--omega0", a->cwt.omega0, "Morlet centre frequency omega0")
      ->capture_default_str();
  cwt->add_option("--freqs-out", a->freqs_out, "also write the row frequencies (float64 [S], Hz)");

  CLI::App* bp = app->add_subcommand(
      "bandpass",
      "Butterworth band-pass (scipy butter(..., 'bandpass', output='sos')) of X [N] "
      "or [B, N], each row on its own");
  bp->add_option("--input", a->input, "input .npy (float32/float64, [N] or [B, N])")->required();
  bp->add_option("--out", a->out, "output .npy (float32, same shape)")->required();
  bp->add_option("--fs", a->fs, "sampling rate, Hz")->required();
  bp->add_option("--low", a->low, "lower band edge, Hz")->required();
  bp->add_option("--high", a->high, "upper band edge, Hz (< fs/2)")->required();
  bp->add_option("--order", a->order, "Butterworth order (sections)");
  bp->add_option("--mode", a->mode,
                 "causal (sosfilt, zero state) or zerophase (sosfiltfilt, odd padding)");

  CLI::App* kde = app->add_subcommand(
      "kde",
      "Gaussian KDE image img(y,x) = sum_m v_m N((x,y); p_m, sigma^2 I): V [M] or [B, M] "
      "-> float32 [H, W] or [B, H, W], row 0 = ymin");
  kde->add_option("--positions", a->positions, "positions .npy [M, 2] (x, y), mm")->required();
  kde->add_option("--values", a->values, "values .npy [M] or [B, M]")->required();
  kde->add_option("--grid", a->grid, "image size HxW")->capture_default_str();
  kde->add_option("--extent", a->extent, "xmin,xmax,ymin,ymax in mm (pixel edges)")
      ->capture_default_str();
  kde->add_option("--sigma", a->kde.sigma_mm, "kernel standard deviation, mm")
      ->capture_default_str();
  kde->add_option("--out", a->out, "output .npy (float32)")->required();

  table.add(app, [a, cwt, bp]() {
    if (cwt->parsed()) return run_cwt(*a);
    return bp->parsed() ? run_bandpass(*a) : run_kde(*a);
  });
}

}  // namespace craft::cli

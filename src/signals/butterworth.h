#pragma once
// Butterworth band-pass design identical to scipy.signal.butter(order, [lo, hi], 'bandpass',
// fs=fs, output='sos') (buttap -> lp2bp_zpk -> bilinear_zpk -> zpk2sos with 'nearest'
// pairing, ported from scipy 1.10), and the filters that run it: causal sosfilt
// (direct-form II transposed, from zero state or warmed) and zero-phase sosfiltfilt with
// scipy's default odd padding.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/ndarray.h"

namespace craft::signals {

/// One second-order section [b0, b1, b2, a0, a1, a2], a0 == 1 (scipy's sos row).
using Section = std::array<double, 6>;
using Sos = std::vector<Section>;

/// `order` sections (filter order 2*order). Throws Error naming the setting and its value for
/// order < 1, fs <= 0, low <= 0, low >= high, or high >= fs/2 (Nyquist). `what` prefixes the
/// messages ("craft signal bandpass", "tactile.ra1").
Sos butter_bandpass(int order, double low_hz, double high_hz, double fs_hz,
                    const std::string& what = "bandpass");

/// scipy.signal.sosfilt_zi: per section [z0, z1], the steady state for a unit step input.
std::vector<std::array<double, 2>> sosfilt_zi(const Sos& sos);

/// A causal cascade with state, fed in chunks (streaming); double precision inside.
class SosFilter {
 public:
  explicit SosFilter(Sos sos);
  /// Zero state (scipy's sosfilt default).
  void reset();
  /// The steady state for a constant input x0 (sosfilt_zi(sos) * x0): no start transient.
  void reset_steady(double x0);
  void process(const float* x, float* y, int64_t n);
  void process(const double* x, double* y, int64_t n);
  double process_one(double x);
  const Sos& sos() const { return sos_; }

 private:
  Sos sos_;
  std::vector<std::array<double, 2>> state_;
};

/// scipy.signal.sosfilt(sos, x) from zero state.
std::vector<double> sosfilt(const Sos& sos, const std::vector<double>& x);

/// scipy.signal.sosfiltfilt(sos, x) with padtype='odd' and the default padlen
/// (3 * (2*nsec + 1 - min(#b2==0, #a2==0))). Throws Error when x is not longer than padlen.
std::vector<double> sosfiltfilt(const Sos& sos, const std::vector<double>& x);

/// scipy's default sosfiltfilt edge (padlen) for this cascade.
int64_t sosfiltfilt_padlen(const Sos& sos);

enum class FilterMode { kCausal, kZeroPhase };
constexpr std::array<EnumName<FilterMode>, 2> enum_names(FilterMode) {
  return {{{FilterMode::kCausal, "causal"}, {FilterMode::kZeroPhase, "zerophase"}}};
}

/// "causal" | "zerophase"; Error naming `what` otherwise.
FilterMode parse_filter_mode(const std::string& text, const std::string& what = "mode");

/// Batch band-pass of x [N] or [B, N] (each row independently): sosfilt from zero state
/// (causal) or sosfiltfilt (zero-phase). Returns float32 of the same shape.
NdArray<float> bandpass(const NdArray<float>& x, const Sos& sos, FilterMode mode);

}  // namespace craft::signals

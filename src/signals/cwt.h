#pragma once
// Continuous wavelet transform with the complex Morlet wavelet, through FFTW (single precision).
//
// Definition (docs/signals.md is the contract):
//   psi(t)  = pi^(-1/4) * exp(i*omega0*t) * exp(-t^2/2)
//   s(f)    = omega0 * fs / (2*pi*f)                      scale in samples
//   W(s, b) = s^(-1/2) * sum_n x[n] * conj(psi((n - b) / s))   n over the signal, zero outside
// The scalogram is |W|. Frequencies are log-spaced from fmin to fmax inclusive, ascending, so
// row 0 is fmin.
//
// Design (after fCWT): one real forward FFT of the zero-padded signal, then per scale a
// spectral multiply restricted to the bins where the wavelet's spectrum is non-negligible and
// one inverse FFT. The FFT size leaves room for the longest wavelet, so the result is the
// linear (zero-extended) correlation, not a circular one. When only every h-th output column
// is needed, the band is folded h-fold and the inverse FFT is h times shorter (exact, since
// ifft(Y)[::h] == ifft(fold_h(Y))). Plans are made once, in the constructor, and reused.

#include <complex>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/ndarray.h"

namespace craft::signals {

/// The wavelet transform's settings. `what` in validate() prefixes messages ("craft signal cwt").
struct CwtSpec {
  double fs_hz = 1000.0;
  double fmin_hz = 5.0;
  double fmax_hz = 150.0;
  int num_scales = 64;
  double omega0 = 6.0;
  /// Throws Error naming the setting and its value: fs <= 0, fmin <= 0, fmin >= fmax,
  /// fmax >= fs/2 (Nyquist), num_scales < 1, omega0 <= 0.
  void validate(const std::string& what = "cwt") const;
};

/// f_i = fmin * (fmax/fmin)^(i/(S-1)), i = 0..S-1, ascending; [fmin] when S == 1.
std::vector<double> cwt_frequencies_hz(const CwtSpec& spec);

/// s = omega0 * fs / (2*pi*f), in samples.
double cwt_scale_samples(double f_hz, double fs_hz, double omega0);

/// The shortest window the wavelet at fmin needs: 2*s(fmin) samples (its envelope's +-1
/// standard deviation, about 1.9 cycles at omega0 = 6).
int64_t cwt_min_window_samples(const CwtSpec& spec);

/// True when n >= 1 has no prime factor above 5: the column hops Cwt folds by.
bool fft_smooth(int64_t n);
/// The integer >= 1 with no prime factor above 5 nearest to `target` (the smaller on a tie): how
/// callers choose a column hop near the one a duration asks for at any sample rate.
int64_t nearest_fft_smooth(double target);

/// Which output columns to produce: b_j = offset + j*hop for j = 0..count-1, in samples of the
/// input (offset may be fractional: W is then the band-limited value between samples).
struct CwtColumns {
  double offset = 0.0;
  int64_t hop = 1;
  int64_t count = -1;  ///< -1: every column from offset to the end of the signal
};

/// A planned transform for signals of exactly `num_samples` samples. Not thread-safe (it owns
/// its work buffers); make one per thread.
class Cwt {
 public:
  /// Throws Error when the spec is invalid, or when num_samples is shorter than
  /// cwt_min_window_samples(spec) (the message names the window and the wavelet's need).
  Cwt(const CwtSpec& spec, int64_t num_samples, const CwtColumns& columns = {});
  ~Cwt();
  Cwt(const Cwt&) = delete;
  Cwt& operator=(const Cwt&) = delete;
  Cwt(Cwt&&) noexcept;
  Cwt& operator=(Cwt&&) noexcept;

  /// |W| of x[num_samples()] into out[num_scales(), num_columns()], row-major, row 0 = fmin.
  void magnitude(const float* x, float* out);
  /// Complex W (for tests and users who need the phase), same layout.
  void transform(const float* x, std::complex<float>* out);

  int64_t num_samples() const;
  int64_t num_scales() const;
  int64_t num_columns() const;
  /// The largest forward FFT size (the one the longest wavelet needs).
  int64_t fft_size() const;
  const std::vector<double>& frequencies_hz() const;
  const std::vector<double>& scales() const;
  const CwtSpec& spec() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The textbook FFT method with no band restriction: full-length spectral multiply and a
/// full-length inverse FFT per scale. Same definition and output as Cwt (all columns); kept
/// as the benchmark baseline that Cwt must beat.
class CwtPlainFft {
 public:
  CwtPlainFft(const CwtSpec& spec, int64_t num_samples);
  ~CwtPlainFft();
  CwtPlainFft(const CwtPlainFft&) = delete;
  CwtPlainFft& operator=(const CwtPlainFft&) = delete;
  void magnitude(const float* x, float* out);
  int64_t num_scales() const;
  int64_t num_samples() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Batch |W|: x is [N] or [B, N]; the result is float32 [S, N] or [B, S, N].
NdArray<float> cwt_magnitude(const NdArray<float>& x, const CwtSpec& spec);

}  // namespace craft::signals

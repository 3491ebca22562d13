#include "signals/butterworth.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>

#include "core/error.h"
#include "signals/checks.h"

namespace craft::signals {

namespace {

using Complex = std::complex<double>;
using detail::check_band;
using detail::refuse;

bool is_real(const Complex& z) {
  return z.imag() == 0.0;
}

/// scipy _cplxreal: one element (positive imaginary part) of each conjugate pair, sorted,
/// followed by the real values, sorted.
std::vector<Complex> cplxreal(std::vector<Complex> z) {
  const double tol = 100 * std::numeric_limits<double>::epsilon();
  std::stable_sort(z.begin(), z.end(), [](const Complex& a, const Complex& b) {
    if (a.real() != b.real()) return a.real() < b.real();
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  std::vector<Complex> reals, positive, negative;
  for (const Complex& v : z) {
    if (std::abs(v.imag()) <= tol * std::abs(v)) {
      reals.emplace_back(v.real(), 0.0);
    } else if (v.imag() > 0) {
      positive.push_back(v);
    } else {
      negative.push_back(v);
    }
  }
  CRAFT_DEMAND(positive.size() == negative.size(), "unpaired complex root");
  // Runs of (nearly) equal real part are sorted by |imag|.
  auto sort_runs = [&](std::vector<Complex>& half) {
    size_t start = 0;
    while (start < half.size()) {
      size_t stop = start + 1;
      while (stop < positive.size() && positive[stop].real() - positive[stop - 1].real() <=
                                           tol * std::abs(positive[stop - 1])) {
        ++stop;
      }
      std::stable_sort(half.begin() + static_cast<long>(start),
                       half.begin() + static_cast<long>(stop),
                       [](const Complex& a, const Complex& b) {
                         return std::abs(a.imag()) < std::abs(b.imag());
                       });
      start = stop;
    }
  };
  sort_runs(positive);
  sort_runs(negative);
  std::vector<Complex> out;
  for (size_t i = 0; i < positive.size(); ++i) {
    out.push_back((positive[i] + std::conj(negative[i])) / 2.0);
  }
  out.insert(out.end(), reals.begin(), reals.end());
  return out;
}

size_t idx_worst(const std::vector<Complex>& p, const std::vector<size_t>& among) {
  size_t best = among.front();
  double best_value = std::abs(1.0 - std::abs(p[best]));
  for (size_t i : among) {
    const double v = std::abs(1.0 - std::abs(p[i]));
    if (v < best_value) {
      best = i;
      best_value = v;
    }
  }
  return best;
}

std::vector<size_t> all_indices(const std::vector<Complex>& v) {
  std::vector<size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), size_t{0});
  return idx;
}

/// scipy _nearest_real_complex_idx: 0 any, 1 real, 2 complex.
size_t nearest_idx(const std::vector<Complex>& from, const Complex& to, int which) {
  std::vector<size_t> order = all_indices(from);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::abs(from[a] - to) < std::abs(from[b] - to);
  });
  for (size_t i : order) {
    if (which == 0 || (which == 1 && is_real(from[i])) || (which == 2 && !is_real(from[i]))) {
      return i;
    }
  }
  CRAFT_DEMAND(false, "no zero to pair with");
  return 0;
}

int count_real(const std::vector<Complex>& v) {
  return static_cast<int>(std::count_if(v.begin(), v.end(), is_real));
}

/// poly(roots) scaled by k, right-aligned into 3 coefficients (scipy _single_zpksos).
std::array<double, 3> poly3(const std::vector<Complex>& roots, double k) {
  std::vector<Complex> c = {1.0};
  for (const Complex& r : roots) {
    std::vector<Complex> next(c.size() + 1, 0.0);
    for (size_t i = 0; i < c.size(); ++i) {
      next[i] += c[i];
      next[i + 1] -= c[i] * r;
    }
    c = next;
  }
  std::array<double, 3> out{0, 0, 0};
  for (size_t i = 0; i < c.size(); ++i) out[3 - c.size() + i] = k * c[i].real();
  return out;
}

Section single_zpksos(const std::vector<Complex>& z, const std::vector<Complex>& p) {
  const auto b = poly3(z, 1.0);
  const auto a = poly3(p, 1.0);
  return {b[0], b[1], b[2], a[0], a[1], a[2]};
}

template <typename T>
T take(std::vector<T>& v, size_t i) {
  T value = v[i];
  v.erase(v.begin() + static_cast<long>(i));
  return value;
}

/// scipy zpk2sos(z, p, k, pairing='nearest') for a digital filter with len(z) == len(p).
Sos zpk2sos(std::vector<Complex> z, std::vector<Complex> p, double k) {
  if (p.size() % 2 == 1) {
    p.push_back(0.0);
    z.push_back(0.0);
  }
  const size_t n_sections = (p.size() + 1) / 2;
  z = cplxreal(z);
  p = cplxreal(p);
  Sos sos(n_sections);
  for (size_t si = n_sections; si-- > 0;) {
    const Complex p1 = take(p, idx_worst(p, all_indices(p)));
    if (is_real(p1) && count_real(p) == 0) {
      const Complex z1 = take(z, nearest_idx(z, p1, 1));
      sos[si] = single_zpksos({z1, 0.0}, {p1, 0.0});
    } else if (p.size() + 1 == z.size() && !is_real(p1) && count_real(p) == 1 &&
               count_real(z) == 1) {
      const Complex z1 = take(z, nearest_idx(z, p1, 2));
      sos[si] = single_zpksos({z1, std::conj(z1)}, {p1, std::conj(p1)});
    } else {
      Complex p2;
      if (is_real(p1)) {
        std::vector<size_t> reals;
        for (size_t i = 0; i < p.size(); ++i) {
          if (is_real(p[i])) reals.push_back(i);
        }
        p2 = take(p, idx_worst(p, reals));
      } else {
        p2 = std::conj(p1);
      }
      if (!z.empty()) {
        const Complex z1 = take(z, nearest_idx(z, p1, 0));
        if (!is_real(z1)) {
          sos[si] = single_zpksos({z1, std::conj(z1)}, {p1, p2});
        } else if (!z.empty()) {
          const Complex z2 = take(z, nearest_idx(z, p1, 1));
          sos[si] = single_zpksos({z1, z2}, {p1, p2});
        } else {
          sos[si] = single_zpksos({z1}, {p1, p2});
        }
      } else {
        sos[si] = single_zpksos({}, {p1, p2});
      }
    }
  }
  for (int i = 0; i < 3; ++i) sos[0][static_cast<size_t>(i)] *= k;
  return sos;
}

}  // namespace

Sos butter_bandpass(int order, double low_hz, double high_hz, double fs_hz,
                    const std::string& what) {
  if (order < 1) refuse(what, "order", "an integer >= 1", order);
  check_band(what, fs_hz, low_hz, high_hz, {"low_hz", "high_hz", "a band edge"});
  const int n = order;
  // buttap: poles on the unit circle's left half, no zeros, gain 1.
  std::vector<Complex> poles;
  for (int m = -n + 1; m < n; m += 2) {
    poles.push_back(-std::exp(Complex(0.0, M_PI * m / (2.0 * n))));
  }
  // Prewarp for the bilinear transform at internal fs = 2.
  const double fs = 2.0;
  const double w1 = 2 * fs * std::tan(M_PI * (2 * low_hz / fs_hz) / fs);
  const double w2 = 2 * fs * std::tan(M_PI * (2 * high_hz / fs_hz) / fs);
  const double bw = w2 - w1;
  const double wo = std::sqrt(w1 * w2);
  // lp2bp_zpk: each pole splits in two; n zeros at the origin; gain bw^n.
  std::vector<Complex> p_bp;
  std::vector<Complex> p_lp;
  for (const Complex& p : poles) p_lp.push_back(p * (bw / 2));
  for (const Complex& p : p_lp) p_bp.push_back(p + std::sqrt(p * p - wo * wo));
  for (const Complex& p : p_lp) p_bp.push_back(p - std::sqrt(p * p - wo * wo));
  std::vector<Complex> z_bp(static_cast<size_t>(n), 0.0);
  double k = std::pow(bw, n);
  // bilinear_zpk: z -> (4 + z) / (4 - z); the n zeros at infinity go to -1.
  const double fs2 = 2.0 * fs;
  std::vector<Complex> z_z, p_z;
  Complex num_prod = 1.0, den_prod = 1.0;
  for (const Complex& z : z_bp) {
    z_z.push_back((fs2 + z) / (fs2 - z));
    num_prod *= fs2 - z;
  }
  for (const Complex& p : p_bp) {
    p_z.push_back((fs2 + p) / (fs2 - p));
    den_prod *= fs2 - p;
  }
  for (int i = 0; i < n; ++i) z_z.push_back(-1.0);
  k *= (num_prod / den_prod).real();
  return zpk2sos(z_z, p_z, k);
}

std::vector<std::array<double, 2>> sosfilt_zi(const Sos& sos) {
  std::vector<std::array<double, 2>> zi(sos.size());
  double scale = 1.0;
  for (size_t i = 0; i < sos.size(); ++i) {
    const Section& s = sos[i];
    const double a0 = s[3];
    const double b0 = s[0] / a0, b1 = s[1] / a0, b2 = s[2] / a0;
    const double a1 = s[4] / a0, a2 = s[5] / a0;
    // lfilter_zi: solve (I - companion(a)^T) zi = b[1:] - a[1:] * b[0].
    const double B0 = b1 - a1 * b0, B1 = b2 - a2 * b0;
    const double z0 = (B0 + B1) / (1.0 + a1 + a2);
    zi[i] = {scale * z0, scale * (B1 - a2 * z0)};
    scale *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
  }
  return zi;
}

SosFilter::SosFilter(Sos sos) : sos_(std::move(sos)), state_(sos_.size(), {0.0, 0.0}) {}

void SosFilter::reset() {
  std::fill(state_.begin(), state_.end(), std::array<double, 2>{0, 0});
}

void SosFilter::reset_steady(double x0) {
  state_ = sosfilt_zi(sos_);
  for (auto& z : state_) {
    z[0] *= x0;
    z[1] *= x0;
  }
}

double SosFilter::process_one(double x) {
  for (size_t i = 0; i < sos_.size(); ++i) {
    const Section& s = sos_[i];
    auto& z = state_[i];
    const double y = s[0] * x + z[0];
    z[0] = s[1] * x - s[4] * y + z[1];
    z[1] = s[2] * x - s[5] * y;
    x = y;
  }
  return x;
}

void SosFilter::process(const float* x, float* y, int64_t n) {
  for (int64_t i = 0; i < n; ++i) y[i] = static_cast<float>(process_one(x[i]));
}

void SosFilter::process(const double* x, double* y, int64_t n) {
  for (int64_t i = 0; i < n; ++i) y[i] = process_one(x[i]);
}

std::vector<double> sosfilt(const Sos& sos, const std::vector<double>& x) {
  SosFilter filter(sos);
  std::vector<double> y(x.size());
  filter.process(x.data(), y.data(), static_cast<int64_t>(x.size()));
  return y;
}

int64_t sosfiltfilt_padlen(const Sos& sos) {
  int64_t zero_b2 = 0, zero_a2 = 0;
  for (const Section& s : sos) {
    zero_b2 += s[2] == 0.0;
    zero_a2 += s[5] == 0.0;
  }
  const int64_t ntaps = 2 * static_cast<int64_t>(sos.size()) + 1 - std::min(zero_b2, zero_a2);
  return 3 * ntaps;
}

std::vector<double> sosfiltfilt(const Sos& sos, const std::vector<double>& x) {
  const int64_t edge = sosfiltfilt_padlen(sos);
  const int64_t n = static_cast<int64_t>(x.size());
  if (n <= edge) {
    throw Error("sosfiltfilt: signal length: expected more than the padding (" +
                std::to_string(edge) + " samples for " + std::to_string(sos.size()) +
                " sections), found " + std::to_string(n));
  }
  // Odd extension by `edge` samples at both ends.
  std::vector<double> ext;
  ext.reserve(static_cast<size_t>(n + 2 * edge));
  for (int64_t i = edge; i >= 1; --i) ext.push_back(2 * x[0] - x[static_cast<size_t>(i)]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (int64_t i = n - 2; i >= n - 1 - edge; --i) {
    ext.push_back(2 * x[static_cast<size_t>(n - 1)] - x[static_cast<size_t>(i)]);
  }
  SosFilter filter(sos);
  filter.reset_steady(ext.front());
  std::vector<double> y(ext.size());
  filter.process(ext.data(), y.data(), static_cast<int64_t>(ext.size()));
  std::reverse(y.begin(), y.end());
  filter.reset_steady(y.front());
  filter.process(y.data(), y.data(), static_cast<int64_t>(y.size()));
  std::reverse(y.begin(), y.end());
  return {y.begin() + edge, y.end() - edge};
}

FilterMode parse_filter_mode(const std::string& text, const std::string& what) {
  return parse_enum<FilterMode>(text, "", what);
}

NdArray<float> bandpass(const NdArray<float>& x, const Sos& sos, FilterMode mode) {
  if (x.rank() != 1 && x.rank() != 2) {
    throw Error("bandpass: input: expected shape [N] or [B, N], found " + shape_string(x.shape));
  }
  const int64_t n = x.shape.back();
  const int64_t rows = x.rank() == 2 ? x.dim(0) : 1;
  NdArray<float> out(x.shape);
  std::vector<double> row(static_cast<size_t>(n));
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t i = 0; i < n; ++i)
      row[static_cast<size_t>(i)] = x.data[static_cast<size_t>(r * n + i)];
    const std::vector<double> y =
        mode == FilterMode::kCausal ? sosfilt(sos, row) : sosfiltfilt(sos, row);
    for (int64_t i = 0; i < n; ++i)
      out.data[static_cast<size_t>(r * n + i)] = static_cast<float>(y[static_cast<size_t>(i)]);
  }
  return out;
}

}  // namespace craft::signals

#include "signals/cwt.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>
#include <type_traits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/error.h"
#include "signals/checks.h"

namespace craft::signals {

namespace {

using detail::check_band;
using detail::num;
using detail::refuse;
using cfloat = std::complex<float>;

/// Half-width of each scale's band in units of the wavelet's spectral std (1/s): the spectrum
/// left out is below exp(-K^2/2) = 1.5e-8 of its peak.
constexpr double kBandSigmas = 6.0;
/// Zero padding after the signal, in units of the largest scale: the wrapped-around tail of
/// the wavelet is below exp(-K^2/2) = 3.7e-6 of its peak, so the result is the linear
/// correlation to float precision.
constexpr double kPadSigmas = 5.0;

const double kPsiHatGain = std::pow(M_PI, -0.25) * std::sqrt(2.0 * M_PI);

/// FFTW_ESTIMATE: the plan follows from the sizes alone, so every process computes the same
/// floats. FFTW_MEASURE picks plans by timing them, and two processes' scalograms then differ in
/// the last bits (the Python package's parity tests with the CLI and the replay caught it).
/// ESTIMATE also leaves the arrays alone while planning, so the zeroed buffers stay zero.
constexpr unsigned kPlanFlags = FFTW_ESTIMATE;

/// FFTW's planner is not thread-safe; execution with new-array functions is.
std::mutex& planner_mutex() {
  static std::mutex mutex;
  return mutex;
}

/// The FFT size for `need` samples that `hop` divides: the cheapest 2^a * base (base in
/// {1, 3, 5, 9, 15}, times the odd part of `hop` where it does not divide it already), by
/// m * (FFTW's relative cost per point for that base). FFTW's single-precision codelets are
/// fastest for 2^a and 5 * 2^a; 9 * 2^a and 15 * 2^a ran 1.2-1.3x slower per point on the
/// build machine (1152 took 0.93 us against 0.76 us for 1280, 1920 1.66 us against 1.37 us for
/// 2048), so the smallest size is not always the fastest. 3 * 2^a is in between.
int64_t choose_fft_size(int64_t need, int64_t hop) {
  if (!fft_smooth(hop)) {
    throw Error("cwt: column hop: expected a hop with prime factors 2, 3 and 5 only, found " +
                std::to_string(hop));
  }
  int64_t odd = hop;
  while (odd % 2 == 0) odd /= 2;
  struct Base {
    int64_t base;
    double cost_per_point;
  };
  constexpr Base kBases[] = {{1, 1.0}, {3, 1.2}, {5, 1.05}, {9, 1.3}, {15, 1.3}};
  int64_t best = 0;
  double best_cost = 0.0;
  for (const Base& b : kBases) {
    const bool divides = b.base % odd == 0;
    int64_t m = divides ? b.base : std::lcm(b.base, odd);
    while (m < need || m % hop != 0) m *= 2;
    const double cost = static_cast<double>(m) * (divides ? b.cost_per_point : 1.3);
    if (best == 0 || cost < best_cost) {
      best = m;
      best_cost = cost;
    }
  }
  return best;
}

/// n zeroed elements from FFTW's aligned allocator, freed with the owner.
template <typename T>
struct FftwBuffer {
  T* data = nullptr;
  explicit FftwBuffer(size_t n = 0) {
    if (n) {
      data = static_cast<T*>(fftwf_malloc(n * sizeof(T)));
      std::memset(data, 0, n * sizeof(T));
    }
  }
  ~FftwBuffer() { fftwf_free(data); }
  FftwBuffer(FftwBuffer&& o) noexcept : data(o.data) { o.data = nullptr; }
  FftwBuffer& operator=(FftwBuffer&& o) noexcept {
    std::swap(data, o.data);
    return *this;
  }
  FftwBuffer(const FftwBuffer&) = delete;
  FftwBuffer& operator=(const FftwBuffer&) = delete;
  /// The complex elements as std::complex<float>, whose layout fftwf_complex shares.
  cfloat* c() {
    static_assert(std::is_same_v<T, fftwf_complex>, "c() is for complex buffers");
    return reinterpret_cast<cfloat*>(data);
  }
};

using FloatBuffer = FftwBuffer<float>;
using ComplexBuffer = FftwBuffer<fftwf_complex>;

struct Plan {
  fftwf_plan plan = nullptr;
  Plan() = default;
  explicit Plan(fftwf_plan p) : plan(p) {
    CRAFT_DEMAND(p != nullptr, "FFTW could not make a plan");
  }
  ~Plan() {
    if (plan) {
      std::lock_guard<std::mutex> lock(planner_mutex());
      fftwf_destroy_plan(plan);
    }
  }
  Plan(Plan&& o) noexcept : plan(o.plan) { o.plan = nullptr; }
  Plan& operator=(Plan&& o) noexcept {
    std::swap(plan, o.plan);
    return *this;
  }
  Plan(const Plan&) = delete;
  Plan& operator=(const Plan&) = delete;
};

/// psi_hat(s * omega) * sqrt(s) at bin k of an M-point spectrum (the principal Gaussian; bins
/// beyond M/2 or below 0 carry its aliased copies when folded mod M).
double kernel_gain(double s, double omega0, int64_t k, int64_t m) {
  const double u = s * 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(m) - omega0;
  return std::sqrt(s) * kPsiHatGain * std::exp(-0.5 * u * u);
}

/// The hot loops get an AVX2+FMA clone (the build targets baseline x86-64; FFTW dispatches on
/// its own).
#if defined(__GNUC__) && defined(__x86_64__)
#define CRAFT_SIMD_CLONES __attribute__((target_clones("avx2,fma", "default")))
#else
#define CRAFT_SIMD_CLONES
#endif

/// |z| for n values. A plain sqrt loop is not vectorized (sqrtf must set errno, so GCC keeps a
/// scalar sqrtss with a branch) and was a quarter of the CWT's time; this packs re^2 + im^2 of 8
/// (AVX2) or 4 (SSE, baseline x86-64) values and takes one vector sqrt. No hypot overflow guard:
/// the values here are far from overflow.
#if defined(__x86_64__)
__attribute__((target("avx2"))) void magnitudes_avx2(const cfloat* z, float* out, int64_t n) {
  const float* p = reinterpret_cast<const float*>(z);
  int64_t j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 a = _mm256_loadu_ps(p + 2 * j);      // re0 im0 re1 im1 | re2 im2 re3 im3
    const __m256 b = _mm256_loadu_ps(p + 2 * j + 8);  // re4 im4 re5 im5 | re6 im6 re7 im7
    const __m256 a2 = _mm256_mul_ps(a, a), b2 = _mm256_mul_ps(b, b);
    // Per 128-bit lane: |0|^2 |1|^2 |4|^2 |5|^2 | |2|^2 |3|^2 |6|^2 |7|^2; then reorder lanes.
    const __m256 sum = _mm256_hadd_ps(a2, b2);
    const __m256 ordered =
        _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(sum), _MM_SHUFFLE(3, 1, 2, 0)));
    _mm256_storeu_ps(out + j, _mm256_sqrt_ps(ordered));
  }
  for (; j < n; ++j) out[j] = std::sqrt(p[2 * j] * p[2 * j] + p[2 * j + 1] * p[2 * j + 1]);
}

void magnitudes_sse(const cfloat* z, float* out, int64_t n) {
  const float* p = reinterpret_cast<const float*>(z);
  int64_t j = 0;
  for (; j + 4 <= n; j += 4) {
    const __m128 a = _mm_loadu_ps(p + 2 * j), b = _mm_loadu_ps(p + 2 * j + 4);
    const __m128 a2 = _mm_mul_ps(a, a), b2 = _mm_mul_ps(b, b);
    const __m128 re2 = _mm_shuffle_ps(a2, b2, _MM_SHUFFLE(2, 0, 2, 0));
    const __m128 im2 = _mm_shuffle_ps(a2, b2, _MM_SHUFFLE(3, 1, 3, 1));
    _mm_storeu_ps(out + j, _mm_sqrt_ps(_mm_add_ps(re2, im2)));
  }
  for (; j < n; ++j) out[j] = std::sqrt(p[2 * j] * p[2 * j] + p[2 * j + 1] * p[2 * j + 1]);
}

void magnitudes(const cfloat* z, float* out, int64_t n) {
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  if (has_avx2) {
    magnitudes_avx2(z, out, n);
  } else {
    magnitudes_sse(z, out, n);
  }
}
#else
void magnitudes(const cfloat* z, float* out, int64_t n) {
  const float* p = reinterpret_cast<const float*>(z);
  for (int64_t j = 0; j < n; ++j)
    out[j] = std::sqrt(p[2 * j] * p[2 * j] + p[2 * j + 1] * p[2 * j + 1]);
}
#endif

/// z[i] += x[i] * g[i].
CRAFT_SIMD_CLONES void multiply_add(const cfloat* x, const cfloat* g, cfloat* z, int64_t n) {
  const float* xf = reinterpret_cast<const float*>(x);
  const float* gf = reinterpret_cast<const float*>(g);
  float* zf = reinterpret_cast<float*>(z);
  for (int64_t i = 0; i < n; ++i) {
    const float xr = xf[2 * i], xi = xf[2 * i + 1], gr = gf[2 * i], gi = gf[2 * i + 1];
    zf[2 * i] += xr * gr - xi * gi;
    zf[2 * i + 1] += xr * gi + xi * gr;
  }
}

int64_t mod(int64_t a, int64_t m) {
  const int64_t r = a % m;
  return r < 0 ? r + m : r;
}

}  // namespace

bool fft_smooth(int64_t n) {
  if (n < 1) return false;
  for (int64_t p : {2, 3, 5}) {
    while (n % p == 0) n /= p;
  }
  return n == 1;
}

int64_t nearest_fft_smooth(double target) {
  if (!(target > 1)) return 1;
  // 2,3,5-smooth numbers are at most ~1.25x apart above 8, so the search is short.
  const auto below = static_cast<int64_t>(std::floor(target));
  int64_t lo = below, hi = below + 1;
  while (!fft_smooth(lo)) --lo;
  while (!fft_smooth(hi)) ++hi;
  return target - static_cast<double>(lo) <= static_cast<double>(hi) - target ? lo : hi;
}

void CwtSpec::validate(const std::string& what) const {
  check_band(what, fs_hz, fmin_hz, fmax_hz, {"fmin_hz", "fmax_hz", "a frequency"});
  if (num_scales < 1) refuse(what, "num_scales", "an integer >= 1", num_scales);
  if (!(omega0 > 0) || !std::isfinite(omega0)) refuse(what, "omega0", "a value > 0", omega0);
}

std::vector<double> cwt_frequencies_hz(const CwtSpec& spec) {
  std::vector<double> f(static_cast<size_t>(spec.num_scales));
  if (spec.num_scales == 1) {
    f[0] = spec.fmin_hz;
    return f;
  }
  const double ratio = std::log(spec.fmax_hz / spec.fmin_hz);
  for (int i = 0; i < spec.num_scales; ++i) {
    f[static_cast<size_t>(i)] = spec.fmin_hz * std::exp(ratio * i / (spec.num_scales - 1));
  }
  f.back() = spec.fmax_hz;
  return f;
}

double cwt_scale_samples(double f_hz, double fs_hz, double omega0) {
  return omega0 * fs_hz / (2.0 * M_PI * f_hz);
}

int64_t cwt_min_window_samples(const CwtSpec& spec) {
  return static_cast<int64_t>(
      std::ceil(2.0 * cwt_scale_samples(spec.fmin_hz, spec.fs_hz, spec.omega0) - 1e-9));
}

struct Cwt::Impl {
  /// Scales whose wavelets fit the same zero padding share one forward FFT of size m (a
  /// short wavelet needs less padding, so high-frequency scales use a shorter, cheaper size).
  struct Level {
    int64_t m = 0;        // forward FFT size
    int64_t l = 0;        // inverse FFT size, m / hop
    bool mirror = false;  // some band reaches past m/2 (aliased copies): needs the full spectrum
    FloatBuffer input;
    ComplexBuffer half;      // m/2 + 1
    ComplexBuffer spectrum;  // m (conjugate-mirrored), only when `mirror`
    ComplexBuffer folded;    // l
    ComplexBuffer output;    // l
    Plan forward, inverse;
    int64_t dirty_lo = 0, dirty_len = 0;  // bins of `folded` written by the last scale
    std::vector<size_t> scale_ids;
  };
  /// One scale's band: first bin (may be < 0 or past m/2: taken mod m) and the kernel values
  /// sqrt(s) psi_hat(s w) e^{i w frac} / m over the band.
  struct Band {
    size_t level = 0;
    int64_t lo = 0;
    std::vector<cfloat> kernel;
  };

  CwtSpec spec;
  int64_t n = 0;      // signal length
  int64_t hop = 1;    // output column hop (fold factor)
  int64_t q0 = 0;     // first output index of the inverse FFTs
  double frac = 0.0;  // sub-hop offset of the columns, in samples
  int64_t count = 0;  // output columns
  std::vector<double> freqs, scales;
  std::vector<Band> bands;
  std::vector<std::unique_ptr<Level>> levels;

  void forward_fft(Level& v, const float* x) {
    std::memcpy(v.input.data, x, static_cast<size_t>(n) * sizeof(float));
    std::memset(v.input.data + n, 0, static_cast<size_t>(v.m - n) * sizeof(float));
    fftwf_execute_dft_r2c(v.forward.plan, v.input.data, v.half.data);
    if (!v.mirror) return;
    cfloat* full = v.spectrum.c();
    const cfloat* half = v.half.c();
    const int64_t h = v.m / 2;
    std::memcpy(full, half, static_cast<size_t>(h + 1) * sizeof(cfloat));
    for (int64_t k = h + 1; k < v.m; ++k) full[k] = std::conj(half[v.m - k]);
  }

  /// Folds scale i's product into its level's `folded` and runs the inverse FFT to `output`.
  void scale_inverse(Level& v, const Band& band) {
    cfloat* z = v.folded.c();
    const int64_t l = v.l, m = v.m;
    // Clear the last scale's bins (the rest is zero already).
    if (v.dirty_len >= l) {
      std::fill(z, z + l, cfloat{});
    } else {
      const int64_t first = std::min(v.dirty_len, l - v.dirty_lo);
      std::fill(z + v.dirty_lo, z + v.dirty_lo + first, cfloat{});
      if (v.dirty_len > first) std::fill(z, z + (v.dirty_len - first), cfloat{});
    }
    const cfloat* x = v.mirror ? v.spectrum.c() : v.half.c();
    const cfloat* g = band.kernel.data();
    const auto len = static_cast<int64_t>(band.kernel.size());
    int64_t kx = mod(band.lo, m);
    int64_t kz = mod(band.lo, l);
    v.dirty_lo = kz;
    v.dirty_len = len;
    if (kz + len <= l && kx + len <= m) {
      multiply_add(x + kx, g, z + kz, len);
    } else {
      int64_t done = 0;
      while (done < len) {
        const int64_t run = std::min({len - done, m - kx, l - kz});
        multiply_add(x + kx, g + done, z + kz, run);
        done += run;
        kx = (kx + run) % m;
        kz = (kz + run) % l;
      }
    }
    fftwf_execute_dft(v.inverse.plan, v.folded.data, v.output.data);
  }

  template <typename Sink>
  void run(const float* x, const Sink& sink) {
    for (auto& level : levels) {
      forward_fft(*level, x);
      for (size_t i : level->scale_ids) {
        scale_inverse(*level, bands[i]);
        sink(i, level->output.c() + q0);
      }
    }
  }
};

Cwt::Cwt(const CwtSpec& spec, int64_t num_samples, const CwtColumns& columns)
    : impl_(std::make_unique<Impl>()) {
  spec.validate("cwt");
  Impl& d = *impl_;
  d.spec = spec;
  d.n = num_samples;
  const int64_t need = cwt_min_window_samples(spec);
  if (num_samples < need) {
    throw Error("cwt: window: expected at least " + std::to_string(need) +
                " samples (2 * scale of the " + num(spec.fmin_hz) +
                " Hz wavelet at fs_hz=" + num(spec.fs_hz) + ", omega0=" + num(spec.omega0) +
                "), found " + std::to_string(num_samples));
  }
  if (columns.hop < 1) refuse("cwt", "columns.hop", "an integer >= 1", columns.hop);
  if (!(columns.offset >= 0) || columns.offset > num_samples - 1) {
    refuse("cwt", "columns.offset", "a position in [0, " + std::to_string(num_samples - 1) + "]",
           columns.offset);
  }
  d.hop = columns.hop;
  const int64_t available =
      static_cast<int64_t>(std::floor((num_samples - 1 - columns.offset) / d.hop)) + 1;
  d.count = columns.count < 0 ? available : columns.count;
  if (d.count > available || d.count == 0) {
    throw Error("cwt: columns.count: expected 1.." + std::to_string(available) +
                " columns from offset " + num(columns.offset) + " with hop " +
                std::to_string(d.hop) + ", found " + std::to_string(d.count));
  }
  d.freqs = cwt_frequencies_hz(spec);
  for (double f : d.freqs) d.scales.push_back(cwt_scale_samples(f, spec.fs_hz, spec.omega0));
  d.q0 = static_cast<int64_t>(std::floor(columns.offset / static_cast<double>(d.hop)));
  d.frac = columns.offset - static_cast<double>(d.q0 * d.hop);

  for (size_t i = 0; i < d.scales.size(); ++i) {
    const double s = d.scales[i];
    const int64_t m =
        choose_fft_size(num_samples + static_cast<int64_t>(std::ceil(kPadSigmas * s)), d.hop);
    size_t level = d.levels.size();
    for (size_t j = 0; j < d.levels.size(); ++j) {
      if (d.levels[j]->m == m) level = j;
    }
    if (level == d.levels.size()) {
      d.levels.push_back(std::make_unique<Impl::Level>());
      d.levels.back()->m = m;
      d.levels.back()->l = m / d.hop;
    }
    Impl::Level& v = *d.levels[level];
    v.scale_ids.push_back(i);
    const double md = static_cast<double>(m);
    const auto k_lo =
        static_cast<int64_t>(std::ceil((spec.omega0 - kBandSigmas) / s * md / (2 * M_PI)));
    const auto k_hi =
        static_cast<int64_t>(std::floor((spec.omega0 + kBandSigmas) / s * md / (2 * M_PI)));
    if (k_lo < 0 || k_hi > m / 2) v.mirror = true;
    Impl::Band band;
    band.level = level;
    band.lo = k_lo;
    band.kernel.reserve(static_cast<size_t>(k_hi - k_lo + 1));
    for (int64_t k = k_lo; k <= k_hi; ++k) {
      const double phase = 2.0 * M_PI * static_cast<double>(k) * d.frac / md;
      const double gain = kernel_gain(s, spec.omega0, k, m) / md;
      band.kernel.emplace_back(static_cast<float>(gain * std::cos(phase)),
                               static_cast<float>(gain * std::sin(phase)));
    }
    d.bands.push_back(std::move(band));
  }

  for (auto& level : d.levels) {
    Impl::Level& v = *level;
    v.input = FloatBuffer(static_cast<size_t>(v.m));
    v.half = ComplexBuffer(static_cast<size_t>(v.m / 2 + 1));
    if (v.mirror) v.spectrum = ComplexBuffer(static_cast<size_t>(v.m));
    v.folded = ComplexBuffer(static_cast<size_t>(v.l));
    v.output = ComplexBuffer(static_cast<size_t>(v.l));
    {
      std::lock_guard<std::mutex> lock(planner_mutex());
      v.forward =
          Plan(fftwf_plan_dft_r2c_1d(static_cast<int>(v.m), v.input.data, v.half.data, kPlanFlags));
      v.inverse = Plan(fftwf_plan_dft_1d(static_cast<int>(v.l), v.folded.data, v.output.data,
                                         FFTW_BACKWARD, kPlanFlags));
    }
  }
}

Cwt::~Cwt() = default;
Cwt::Cwt(Cwt&&) noexcept = default;
Cwt& Cwt::operator=(Cwt&&) noexcept = default;

void Cwt::magnitude(const float* x, float* out) {
  Impl& d = *impl_;
  d.run(x, [&](size_t i, const cfloat* y) {
    magnitudes(y, out + static_cast<int64_t>(i) * d.count, d.count);
  });
}

void Cwt::transform(const float* x, std::complex<float>* out) {
  Impl& d = *impl_;
  d.run(x, [&](size_t i, const cfloat* y) {
    std::memcpy(out + static_cast<int64_t>(i) * d.count, y,
                static_cast<size_t>(d.count) * sizeof(cfloat));
  });
}

int64_t Cwt::num_samples() const {
  return impl_->n;
}
int64_t Cwt::num_scales() const {
  return static_cast<int64_t>(impl_->scales.size());
}
int64_t Cwt::num_columns() const {
  return impl_->count;
}
int64_t Cwt::fft_size() const {
  return impl_->levels.empty() ? 0 : impl_->levels.front()->m;
}
const std::vector<double>& Cwt::frequencies_hz() const {
  return impl_->freqs;
}
const std::vector<double>& Cwt::scales() const {
  return impl_->scales;
}
const CwtSpec& Cwt::spec() const {
  return impl_->spec;
}

struct CwtPlainFft::Impl {
  int64_t n = 0, m = 0;
  std::vector<std::vector<float>> kernels;  // [S][m] real gains / m
  FloatBuffer input;
  ComplexBuffer half_spectrum, product, output;
  Plan forward, inverse;
};

CwtPlainFft::CwtPlainFft(const CwtSpec& spec, int64_t num_samples)
    : impl_(std::make_unique<Impl>()) {
  spec.validate("cwt");
  Impl& d = *impl_;
  d.n = num_samples;
  const auto freqs = cwt_frequencies_hz(spec);
  const double s_max = cwt_scale_samples(freqs.front(), spec.fs_hz, spec.omega0);
  d.m = 1;
  while (d.m < num_samples + static_cast<int64_t>(std::ceil(kPadSigmas * s_max))) d.m *= 2;
  for (double f : freqs) {
    const double s = cwt_scale_samples(f, spec.fs_hz, spec.omega0);
    std::vector<float> kernel(static_cast<size_t>(d.m), 0.0f);
    // Positive frequencies only (bins 0..m/2): the analytic wavelet's spectrum.
    for (int64_t k = 0; k <= d.m / 2; ++k) {
      kernel[static_cast<size_t>(k)] =
          static_cast<float>(kernel_gain(s, spec.omega0, k, d.m) / static_cast<double>(d.m));
    }
    d.kernels.push_back(std::move(kernel));
  }
  d.input = FloatBuffer(static_cast<size_t>(d.m));
  d.half_spectrum = ComplexBuffer(static_cast<size_t>(d.m / 2 + 1));
  d.product = ComplexBuffer(static_cast<size_t>(d.m));
  d.output = ComplexBuffer(static_cast<size_t>(d.m));
  std::lock_guard<std::mutex> lock(planner_mutex());
  d.forward = Plan(
      fftwf_plan_dft_r2c_1d(static_cast<int>(d.m), d.input.data, d.half_spectrum.data, kPlanFlags));
  d.inverse = Plan(fftwf_plan_dft_1d(static_cast<int>(d.m), d.product.data, d.output.data,
                                     FFTW_BACKWARD, kPlanFlags));
}

CwtPlainFft::~CwtPlainFft() = default;

void CwtPlainFft::magnitude(const float* x, float* out) {
  Impl& d = *impl_;
  std::memcpy(d.input.data, x, static_cast<size_t>(d.n) * sizeof(float));
  std::memset(d.input.data + d.n, 0, static_cast<size_t>(d.m - d.n) * sizeof(float));
  fftwf_execute_dft_r2c(d.forward.plan, d.input.data, d.half_spectrum.data);
  const cfloat* half = d.half_spectrum.c();
  cfloat* prod = d.product.c();
  for (size_t i = 0; i < d.kernels.size(); ++i) {
    const float* g = d.kernels[i].data();
    for (int64_t k = 0; k <= d.m / 2; ++k) prod[k] = {half[k].real() * g[k], half[k].imag() * g[k]};
    for (int64_t k = d.m / 2 + 1; k < d.m; ++k) prod[k] = 0.0f;
    fftwf_execute_dft(d.inverse.plan, d.product.data, d.output.data);
    magnitudes(d.output.c(), out + static_cast<int64_t>(i) * d.n, d.n);
  }
}

int64_t CwtPlainFft::num_scales() const {
  return static_cast<int64_t>(impl_->kernels.size());
}
int64_t CwtPlainFft::num_samples() const {
  return impl_->n;
}

NdArray<float> cwt_magnitude(const NdArray<float>& x, const CwtSpec& spec) {
  if (x.rank() != 1 && x.rank() != 2) {
    throw Error("cwt: input: expected shape [N] or [B, N], found " + shape_string(x.shape));
  }
  const int64_t n = x.shape.back();
  const int64_t batch = x.rank() == 2 ? x.dim(0) : 1;
  Cwt cwt(spec, n);
  std::vector<int64_t> shape = {spec.num_scales, n};
  if (x.rank() == 2) shape.insert(shape.begin(), batch);
  NdArray<float> out(shape);
  for (int64_t b = 0; b < batch; ++b) {
    cwt.magnitude(x.data.data() + b * n, out.data.data() + b * spec.num_scales * n);
  }
  return out;
}

}  // namespace craft::signals

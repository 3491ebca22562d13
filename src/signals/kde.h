#pragma once
// The SA spatial pressure image: a Gaussian kernel at each magnetometer, weighted by its value.
//
//   img(y, x) = sum_m v_m * N((x, y); p_m, sigma^2 I)
//             = sum_m v_m / (2*pi*sigma^2) * exp(-((x - px_m)^2 + (y - py_m)^2) / (2*sigma^2))
//
// Pixel centres: x_ix = xmin + (ix + 1/2) * (xmax - xmin) / W, y_iy = ymin + (iy + 1/2) *
// (ymax - ymin) / H; row 0 is ymin. Units: positions and sigma in mm, values in the sensor's
// unit (uT), so the image is in uT/mm^2.

#include <cstdint>
#include <string>
#include <vector>

#include "core/ndarray.h"

namespace craft::signals {

struct KdeGrid {
  int64_t height = 32;
  int64_t width = 32;
  double xmin_mm = -10.0;
  double xmax_mm = 10.0;
  double ymin_mm = -10.0;
  double ymax_mm = 10.0;
  double sigma_mm = 3.0;
  /// Throws Error naming the setting and value: height/width < 1, xmin >= xmax, ymin >= ymax,
  /// sigma <= 0.
  void validate(const std::string& what = "kde") const;
};

/// The kernel is separable, so the image is Gy^T * diag(v) * Gx with the per-magnetometer 1-D
/// Gaussians precomputed once for a fixed layout: O(M*(H + W) + M*H*W) per image.
class KdeImager {
 public:
  /// positions_mm: [M, 2] as (x, y) pairs, row-major.
  KdeImager(const std::vector<float>& positions_mm, const KdeGrid& grid);
  int64_t num_points() const { return num_points_; }
  const KdeGrid& grid() const { return grid_; }
  /// values[M] -> out[H, W].
  void image(const float* values, float* out) const;

 private:
  KdeGrid grid_;
  int64_t num_points_ = 0;
  std::vector<float> gx_;  ///< [M, W], includes 1/(2*pi*sigma^2)
  std::vector<float> gy_;  ///< [M, H]
};

/// Batch: positions [M, 2]; values [M] or [B, M] -> float32 [H, W] or [B, H, W].
NdArray<float> kde_images(const NdArray<float>& positions_mm, const NdArray<float>& values,
                          const KdeGrid& grid);

}  // namespace craft::signals

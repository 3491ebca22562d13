#include "signals/kde.h"

#include <cmath>

#include "core/error.h"
#include "signals/checks.h"

namespace craft::signals {

using detail::num;
using detail::refuse;

void KdeGrid::validate(const std::string& what) const {
  if (height < 1) refuse(what, "height", "an integer >= 1", static_cast<double>(height));
  if (width < 1) refuse(what, "width", "an integer >= 1", static_cast<double>(width));
  if (!(xmin_mm < xmax_mm))
    refuse(what, "xmin_mm", "a value below xmax_mm=" + num(xmax_mm), xmin_mm);
  if (!(ymin_mm < ymax_mm))
    refuse(what, "ymin_mm", "a value below ymax_mm=" + num(ymax_mm), ymin_mm);
  if (!(sigma_mm > 0) || !std::isfinite(sigma_mm))
    refuse(what, "sigma_mm", "a width > 0 mm", sigma_mm);
}

KdeImager::KdeImager(const std::vector<float>& positions_mm, const KdeGrid& grid) : grid_(grid) {
  grid.validate();
  if (positions_mm.size() % 2 != 0 || positions_mm.empty()) {
    throw Error("kde: positions: expected [M, 2] (x, y) pairs with M >= 1, found " +
                std::to_string(positions_mm.size()) + " numbers");
  }
  num_points_ = static_cast<int64_t>(positions_mm.size() / 2);
  const double inv_two_var = 1.0 / (2.0 * grid.sigma_mm * grid.sigma_mm);
  const double norm = 1.0 / (2.0 * M_PI * grid.sigma_mm * grid.sigma_mm);
  const double dx = (grid.xmax_mm - grid.xmin_mm) / static_cast<double>(grid.width);
  const double dy = (grid.ymax_mm - grid.ymin_mm) / static_cast<double>(grid.height);
  gx_.resize(static_cast<size_t>(num_points_ * grid.width));
  gy_.resize(static_cast<size_t>(num_points_ * grid.height));
  for (int64_t m = 0; m < num_points_; ++m) {
    const double px = positions_mm[static_cast<size_t>(2 * m)];
    const double py = positions_mm[static_cast<size_t>(2 * m + 1)];
    for (int64_t ix = 0; ix < grid.width; ++ix) {
      const double x = grid.xmin_mm + (static_cast<double>(ix) + 0.5) * dx - px;
      gx_[static_cast<size_t>(m * grid.width + ix)] =
          static_cast<float>(norm * std::exp(-x * x * inv_two_var));
    }
    for (int64_t iy = 0; iy < grid.height; ++iy) {
      const double y = grid.ymin_mm + (static_cast<double>(iy) + 0.5) * dy - py;
      gy_[static_cast<size_t>(m * grid.height + iy)] =
          static_cast<float>(std::exp(-y * y * inv_two_var));
    }
  }
}

void KdeImager::image(const float* values, float* out) const {
  const int64_t h = grid_.height, w = grid_.width;
  std::fill(out, out + h * w, 0.0f);
  for (int64_t m = 0; m < num_points_; ++m) {
    const float* gx = gx_.data() + m * w;
    const float* gy = gy_.data() + m * h;
    for (int64_t iy = 0; iy < h; ++iy) {
      const float a = values[m] * gy[iy];
      float* row = out + iy * w;
      for (int64_t ix = 0; ix < w; ++ix) row[ix] += a * gx[ix];
    }
  }
}

NdArray<float> kde_images(const NdArray<float>& positions_mm, const NdArray<float>& values,
                          const KdeGrid& grid) {
  if (positions_mm.rank() != 2 || positions_mm.dim(1) != 2) {
    throw Error("kde: positions: expected shape [M, 2], found " + shape_string(positions_mm.shape));
  }
  const int64_t m = positions_mm.dim(0);
  if ((values.rank() != 1 && values.rank() != 2) || values.shape.back() != m) {
    throw Error("kde: values: expected shape [" + std::to_string(m) + "] or [B, " +
                std::to_string(m) + "] (M from positions), found " + shape_string(values.shape));
  }
  KdeImager imager(positions_mm.data, grid);
  const int64_t batch = values.rank() == 2 ? values.dim(0) : 1;
  std::vector<int64_t> shape = {grid.height, grid.width};
  if (values.rank() == 2) shape.insert(shape.begin(), batch);
  NdArray<float> out(shape);
  for (int64_t b = 0; b < batch; ++b) {
    imager.image(values.data.data() + b * m, out.data.data() + b * grid.height * grid.width);
  }
  return out;
}

}  // namespace craft::signals

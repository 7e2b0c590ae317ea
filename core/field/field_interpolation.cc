#include "core/field/field_interpolation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace diamesh {

double InterpolateField(const ScalarField& field, int N, const double* x) {
  const int d = field.dim;
  const int64_t side = int64_t{1} << N;
  int64_t base[kMaxDim];
  double t[kMaxDim];
  unsigned active = 0;
  for (int k = 0; k < d; ++k) {
    const double u = std::clamp(std::ldexp(x[k], N), 0.0, double(side));
    int64_t i = static_cast<int64_t>(std::floor(u));
    if (i >= side) i = side;
    base[k] = i;
    t[k] = u - double(i);
    if (t[k] > 0) active |= 1u << k;
  }
  double sum = 0;
  // Only the corners along the axes with a fractional part.
  for (unsigned j = active;; j = (j - 1) & active) {
    double w = 1;
    int64_t index = 0;
    for (int k = d - 1; k >= 0; --k) {
      const bool up = (j >> k) & 1u;
      if ((active >> k) & 1u) w *= up ? t[k] : 1 - t[k];
      index = index * field.size[k] + base[k] + (up ? 1 : 0);
    }
    sum += w * field.values[index];
    if (j == 0) break;
  }
  return sum;
}

double FieldAtGridPoint(const ScalarField& field, int N, int grid, const Point& p) {
  const int d = field.dim;
  const int shift = grid - N;
  if (shift == 0) return field.at(p);
  const uint32_t frac_mask = (uint32_t{1} << shift) - 1;
  const double unit = std::ldexp(1.0, -shift);
  Point base{};
  int axes[kMaxDim];
  double t[kMaxDim];
  int m = 0;  // the axes where p is between samples
  for (int k = 0; k < d; ++k) {
    base[k] = p[k] >> shift;
    if (const uint32_t frac = p[k] & frac_mask; frac != 0) {
      axes[m] = k;
      t[m++] = frac * unit;
    }
  }
  if (m == 0) return field.at(base);
  double sum = 0;
  for (unsigned j = 0; j < (1u << m); ++j) {
    Point q = base;
    double w = 1;
    for (int i = 0; i < m; ++i) {
      const bool up = (j >> i) & 1u;
      q[axes[i]] += up;
      w *= up ? t[i] : 1 - t[i];
    }
    sum += w * field.at(q);
  }
  return sum;
}

std::vector<float> FieldAtVertices(const ScalarField& field, int N, const SimplexMesh& mesh) {
  if (mesh.grid < N) {
    return SampleAtVertices(mesh, [&](const double* x) { return InterpolateField(field, N, x); });
  }
  const int d = mesh.dim;
  std::vector<float> values(mesh.num_vertices());
  Point p{};
  for (size_t v = 0; v < values.size(); ++v) {
    for (int k = 0; k < d; ++k) p[k] = mesh.coords[v * d + k];
    values[v] = static_cast<float>(FieldAtGridPoint(field, N, mesh.grid, p));
  }
  return values;
}

std::vector<float> SampleAtVertices(const SimplexMesh& mesh,
                                    const std::function<double(const double*)>& f) {
  const int d = mesh.dim;
  const double scale = std::ldexp(1.0, -mesh.grid);
  std::vector<float> values(mesh.num_vertices());
  double x[kMaxDim];
  for (size_t v = 0; v < values.size(); ++v) {
    for (int k = 0; k < d; ++k) x[k] = mesh.coords[v * d + k] * scale;
    values[v] = static_cast<float>(f(x));
  }
  return values;
}

}  // namespace diamesh

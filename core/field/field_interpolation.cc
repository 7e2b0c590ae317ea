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

std::vector<float> FieldAtVertices(const ScalarField& field, int N, const SimplexMesh& mesh) {
  std::vector<float> values(mesh.num_vertices());
  double x[kMaxDim];
  for (size_t v = 0; v < values.size(); ++v) {
    for (int k = 0; k < mesh.dim; ++k) {
      x[k] = std::ldexp(double(mesh.coords[v * mesh.dim + k]), -mesh.grid);
    }
    values[v] = static_cast<float>(InterpolateField(field, N, x));
  }
  return values;
}

}  // namespace diamesh

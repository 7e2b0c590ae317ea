#include "core/field/grid_sampling.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace diamesh {

std::optional<Padding> ParsePadding(std::string_view name) {
  if (name == "clamp") return Padding::kClamp;
  if (name == "zero") return Padding::kZero;
  if (name == "min") return Padding::kMin;
  return std::nullopt;
}

int VertexGridLevelFor(int64_t max_side) {
  int N = 0;
  while ((int64_t{1} << N) + 1 < max_side) ++N;
  return N;
}

absl::Status CheckVertexGridLevel(int d, int N) {
  if (!IsSupportedDim(d)) {
    return absl::InvalidArgumentError(
        absl::StrCat("dimension ", d, " is not in [", kMinDim, ", ", kMaxDim, "]"));
  }
  if (N < 0 || N > MaxLevel(d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "grid level ", N, " is not in [0, ", MaxLevel(d), "] for dimension ", d));
  }
  const int64_t side = (int64_t{1} << N) + 1;
  if (side > kMaxVolumeSide) {
    return absl::InvalidArgumentError(
        absl::StrCat("grid level ", N, " has ", side, " samples per axis, more than the "
                     "maximum of ", kMaxVolumeSide));
  }
  int64_t total = 1;
  for (int k = 0; k < d; ++k) {
    total *= side;
    if (total > kMaxVolumeSamples) {
      return absl::InvalidArgumentError(absl::StrCat(
          "a grid of level ", N, " in dimension ", d, " (", side, "^", d,
          " samples) exceeds the maximum of ", kMaxVolumeSamples, " samples"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckVertexGrid(const ScalarField& field, int N) {
  if (absl::Status st = ValidateScalarField(field); !st.ok()) return st;
  if (absl::Status st = CheckVertexGridLevel(field.dim, N); !st.ok()) return st;
  const int64_t side = (int64_t{1} << N) + 1;
  for (int k = 0; k < field.dim; ++k) {
    if (field.size[k] != side) {
      return absl::InvalidArgumentError(absl::StrCat(
          "a ", ShapeToString(field), " field is not a vertex grid of level ", N,
          " (", side, " samples per axis)"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<ScalarField> ToVertexGridAtLevel(const ScalarField& volume, int N,
                                                Padding padding) {
  if (absl::Status st = ValidateScalarField(volume); !st.ok()) return st;
  const int d = volume.dim;
  if (absl::Status st = CheckVertexGridLevel(d, N); !st.ok()) return st;
  const int64_t side = (int64_t{1} << N) + 1;
  for (int k = 0; k < d; ++k) {
    if (volume.size[k] > side) {
      return absl::InvalidArgumentError(absl::StrCat(
          "a ", ShapeToString(volume), " volume does not fit the vertex grid of level ",
          N, ": axis ", k + 1, " has ", volume.size[k], " samples, the grid ", side));
    }
  }
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  for (int k = 0; k < d; ++k) size[k] = side;
  absl::StatusOr<ScalarField> made = MakeScalarField(d, size);
  if (!made.ok()) return made.status();
  ScalarField grid = *std::move(made);
  const float fill = padding == Padding::kMin ? volume.range().min : 0.0f;
  // Rows along x: copy the volume's row, then pad its tail.
  const int64_t sx = volume.size[0];
  Point c{};
  int64_t out = 0;
  for (;;) {
    bool outside = false;
    Point src{};
    for (int k = 1; k < d; ++k) {
      if (c[k] >= volume.size[k]) outside = true;
      src[k] = static_cast<uint32_t>(std::min<int64_t>(c[k], volume.size[k] - 1));
    }
    float* row = grid.values.data() + out;
    if (outside && padding != Padding::kClamp) {
      std::fill(row, row + side, fill);
    } else {
      const float* in = volume.values.data() + volume.Index(src);
      std::copy(in, in + sx, row);
      std::fill(row + sx, row + side, padding == Padding::kClamp ? in[sx - 1] : fill);
    }
    out += side;
    int k = 1;
    while (k < d && ++c[k] == side) c[k++] = 0;
    if (k == d) break;
  }
  return grid;
}

absl::StatusOr<ScalarField> ToVertexGrid(const ScalarField& volume, Padding padding,
                                         int* N_out) {
  if (absl::Status st = ValidateScalarField(volume); !st.ok()) return st;
  int64_t max_side = 1;
  for (int k = 0; k < volume.dim; ++k) max_side = std::max(max_side, volume.size[k]);
  const int N = VertexGridLevelFor(max_side);
  absl::StatusOr<ScalarField> grid = ToVertexGridAtLevel(volume, N, padding);
  if (grid.ok() && N_out != nullptr) *N_out = N;
  return grid;
}

}  // namespace diamesh

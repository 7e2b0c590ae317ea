#include "core/field/scalar_field.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace diamesh {
namespace {

// Checks dim and the first dim sizes against the limits.
absl::Status CheckShape(int dim, const std::array<int64_t, kMaxDim>& size) {
  if (!IsSupportedDim(dim)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "field dimension ", dim, " is not in [", kMinDim, ", ", kMaxDim, "]"));
  }
  int64_t total = 1;
  for (int k = 0; k < dim; ++k) {
    if (size[k] < 1 || size[k] > kMaxVolumeSide) {
      return absl::InvalidArgumentError(
          absl::StrCat("size ", size[k], " of axis ", k + 1, " is not in [1, ",
                       kMaxVolumeSide, "]"));
    }
    total *= size[k];  // checked at each step, so it cannot overflow
    if (total > kMaxVolumeSamples) {
      std::string shape;
      for (int j = 0; j < dim; ++j) absl::StrAppend(&shape, j ? "x" : "", size[j]);
      return absl::InvalidArgumentError(
          absl::StrCat("a ", shape, " field has more than the maximum of ",
                       kMaxVolumeSamples, " samples"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

int64_t ScalarField::SampleCount() const {
  int64_t n = 1;
  for (int k = 0; k < dim; ++k) n *= size[k];
  return n;
}

ValueRange ScalarField::range() const {
  if (values.empty()) return {};
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return {*lo, *hi};
}

absl::StatusOr<ScalarField> MakeScalarField(int dim,
                                            const std::array<int64_t, kMaxDim>& size) {
  if (absl::Status st = CheckShape(dim, size); !st.ok()) return st;
  ScalarField f;
  f.dim = dim;
  for (int k = 0; k < dim; ++k) f.size[k] = size[k];
  f.values.assign(f.SampleCount(), 0.0f);
  return f;
}

absl::Status ValidateScalarField(const ScalarField& field) {
  if (absl::Status st = CheckShape(field.dim, field.size); !st.ok()) return st;
  for (int k = field.dim; k < kMaxDim; ++k) {
    if (field.size[k] != 1) {
      return absl::InvalidArgumentError(
          absl::StrCat("size of unused axis ", k + 1, " is ", field.size[k], ", not 1"));
    }
  }
  if (static_cast<int64_t>(field.values.size()) != field.SampleCount()) {
    return absl::InvalidArgumentError(
        absl::StrCat("a ", ShapeToString(field), " field has ", field.values.size(),
                     " values, expected ", field.SampleCount()));
  }
  return absl::OkStatus();
}

std::string ShapeToString(const ScalarField& field) {
  std::string s;
  for (int k = 0; k < field.dim; ++k) absl::StrAppend(&s, k ? "x" : "", field.size[k]);
  return s;
}

}  // namespace diamesh

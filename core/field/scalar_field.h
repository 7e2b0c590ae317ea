// Scalar fields: samples of a function on a regular grid.
//
// A field of dimension d has size[k] samples along axis k (k < d); sample
// (i_0, ..., i_{d-1}) is values[i_0 + S_0 * (i_1 + S_1 * (i_2 + ...))], so x
// varies fastest, as in the raw volumes of /work/shared/data. Entries of size
// past dim are 1. Sample coordinates are Points (hypercube.h): a field on the
// vertex grid of level N (grid_sampling.h) has its sample c at c / 2^N.
#ifndef DIAMESH_CORE_FIELD_SCALAR_FIELD_H_
#define DIAMESH_CORE_FIELD_SCALAR_FIELD_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/hypercube.h"

namespace diamesh {

// Limits on the fields the project reads and makes: at most kMaxVolumeSide
// samples along an axis (a vertex grid of level 12 has 4097), and at most
// kMaxVolumeSamples samples in all (1 GiB of floats).
inline constexpr int64_t kMaxVolumeSide = 4097;
inline constexpr int64_t kMaxVolumeSamples = int64_t{1} << 28;

// The smallest and largest sample value (both 0 for an empty field).
struct ValueRange {
  float min = 0;
  float max = 0;
  double span() const { return double{max} - double{min}; }
};

struct ScalarField {
  int dim = 0;
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  std::vector<float> values;

  // The product of size[0..dim).
  int64_t SampleCount() const;
  // The index into values of sample p ([in] p_k < size[k] for k < dim).
  int64_t Index(const Point& p) const {
    int64_t index = 0;
    for (int k = dim - 1; k >= 0; --k) index = index * size[k] + p[k];
    return index;
  }
  float at(const Point& p) const { return values[Index(p)]; }
  // Distance in values between neighbours along axis k.
  int64_t Stride(int k) const {
    int64_t s = 1;
    for (int j = 0; j < k; ++j) s *= size[j];
    return s;
  }
  ValueRange range() const;
};

// A field of the given shape, every sample 0.
// [in] dim in [kMinDim, kMaxDim]; [in] size: the first dim entries, each in
// [1, kMaxVolumeSide], with at most kMaxVolumeSamples samples in all;
// later entries are ignored (set to 1). INVALID_ARGUMENT otherwise.
absl::StatusOr<ScalarField> MakeScalarField(int dim,
                                            const std::array<int64_t, kMaxDim>& size);

// OK when dim is supported, the sizes are within the limits above, entries
// past dim are 1, and values has SampleCount() entries.
absl::Status ValidateScalarField(const ScalarField& field);

// "64x64x64".
std::string ShapeToString(const ScalarField& field);

}  // namespace diamesh

#endif  // DIAMESH_CORE_FIELD_SCALAR_FIELD_H_

#include "core/field/synthetic_fields.h"

#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/field/grid_sampling.h"

namespace diamesh {
namespace {

double Sphere(int d, const double* x) {
  double c[kMaxDim];
  int n = d;
  for (int k = 0; k < d; ++k) c[k] = 0.5;
  if (d >= 4) {
    n = d - 1;
    c[0] = 0.3 + 0.4 * x[d - 1];
  }
  double r2 = 0;
  for (int k = 0; k < n; ++k) r2 += (x[k] - c[k]) * (x[k] - c[k]);
  return std::sqrt(r2) - 0.3;
}

double Torus(int d, const double* x) {
  constexpr double kR = 0.3, kr = 0.1;
  const double rho = std::hypot(x[0] - 0.5, x[1] - 0.5);
  double q2 = (rho - kR) * (rho - kR);
  for (int k = 2; k < d; ++k) q2 += (x[k] - 0.5) * (x[k] - 0.5);
  return std::sqrt(q2) - kr;
}

double MarschnerLobb(const double* x) {
  constexpr double kFm = 6, kAlpha = 0.25;
  const double pi = std::numbers::pi;
  const double px = 2 * x[0] - 1, py = 2 * x[1] - 1, pz = 2 * x[2] - 1;
  const double r = std::sqrt(px * px + py * py);
  const double rho = std::cos(2 * pi * kFm * std::cos(pi * r / 2));
  return (1 - std::sin(pi * pz / 2) + kAlpha * (1 + rho)) / (2 * (1 + kAlpha));
}

double Hydrogen(const double* x) {
  const double qx = 40 * (x[0] - 0.5), qy = 40 * (x[1] - 0.5), qz = 40 * (x[2] - 0.5);
  const double r2 = qx * qx + qy * qy + qz * qz;
  const double a = 3 * qz * qz - r2;
  // Maximum: on the z axis, a = 2 r^2, a^2 e^{-2r/3} = 4 r^4 e^{-2r/3},
  // largest at r = 6: 4 * 1296 * e^{-4}.
  static const double kScale = 1.0 / (4 * 1296 * std::exp(-4.0));
  return a * a * std::exp(-2 * std::sqrt(r2) / 3) * kScale;
}

}  // namespace

std::optional<SyntheticKind> ParseSyntheticKind(std::string_view name) {
  if (name == "sphere") return SyntheticKind::kSphere;
  if (name == "torus") return SyntheticKind::kTorus;
  if (name == "marschner-lobb") return SyntheticKind::kMarschnerLobb;
  if (name == "hydrogen") return SyntheticKind::kHydrogen;
  return std::nullopt;
}

std::string_view SyntheticKindName(SyntheticKind kind) {
  switch (kind) {
    case SyntheticKind::kSphere: return "sphere";
    case SyntheticKind::kTorus: return "torus";
    case SyntheticKind::kMarschnerLobb: return "marschner-lobb";
    case SyntheticKind::kHydrogen: return "hydrogen";
  }
  return "?";
}

double SyntheticValue(SyntheticKind kind, int d, const double* x) {
  switch (kind) {
    case SyntheticKind::kSphere: return Sphere(d, x);
    case SyntheticKind::kTorus: return Torus(d, x);
    case SyntheticKind::kMarschnerLobb: return MarschnerLobb(x);
    case SyntheticKind::kHydrogen: return Hydrogen(x);
  }
  return 0;
}

absl::StatusOr<ScalarField> SampleSynthetic(SyntheticKind kind, int d, int N) {
  const std::string name(SyntheticKindName(kind));
  const bool only3d = kind == SyntheticKind::kMarschnerLobb || kind == SyntheticKind::kHydrogen;
  if (only3d && d != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("the ", name, " field is defined in 3D only, not in ", d, "D"));
  }
  if (absl::Status st = CheckVertexGridLevel(d, N); !st.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the ", name, " field: ", std::string(st.message())));
  }
  const int64_t side = (int64_t{1} << N) + 1;
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  for (int k = 0; k < d; ++k) size[k] = side;
  absl::StatusOr<ScalarField> made = MakeScalarField(d, size);
  if (!made.ok()) return made.status();
  ScalarField f = *std::move(made);
  const double inv = std::ldexp(1.0, -N);
  int64_t c[kMaxDim] = {};
  double x[kMaxDim] = {};
  for (float& v : f.values) {
    for (int k = 0; k < d; ++k) x[k] = c[k] * inv;
    v = static_cast<float>(SyntheticValue(kind, d, x));
    int k = 0;
    while (k < d && ++c[k] == side) c[k++] = 0;
  }
  return f;
}

}  // namespace diamesh

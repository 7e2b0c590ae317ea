#include "server/request_parsing.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace diamesh::server {

absl::Status BadArg(const std::string& field, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", what));
}

std::string PointString(int d, const Point& p) {
  return absl::StrCat("(", absl::StrJoin(p.begin(), p.begin() + d, ", "), ")");
}

UnitBox WholeDomain(int d) {
  UnitBox box;
  for (int k = 0; k < d; ++k) box.hi[k] = 1;
  return box;
}

absl::StatusOr<std::array<double, kMaxDim>> ParsePoint(
    int d, const google::protobuf::RepeatedField<double>& v, const std::string& field) {
  if (v.size() != d) {
    return BadArg(field, absl::StrCat("has ", v.size(), " coordinates, the mesh has dimension ", d));
  }
  std::array<double, kMaxDim> x{};
  for (int k = 0; k < d; ++k) {
    if (!std::isfinite(v[k]) || v[k] < 0 || v[k] > 1) {
      return BadArg(field, absl::StrCat("coordinate ", k + 1, " = ", v[k], " is outside [0, 1]"));
    }
    x[k] = v[k];
  }
  return x;
}

absl::StatusOr<UnitBox> ParseBox(int d, const v1::Box& b, const std::string& field) {
  absl::StatusOr<std::array<double, kMaxDim>> lo = ParsePoint(d, b.lo(), field + ".lo");
  if (!lo.ok()) return lo.status();
  absl::StatusOr<std::array<double, kMaxDim>> hi = ParsePoint(d, b.hi(), field + ".hi");
  if (!hi.ok()) return hi.status();
  UnitBox box{*lo, *hi};
  for (int k = 0; k < d; ++k) {
    if (box.lo[k] > box.hi[k]) {
      return BadArg(field, absl::StrCat("lo[", k, "] = ", box.lo[k], " > hi[", k, "] = ", box.hi[k]));
    }
  }
  return box;
}

bool HasBox(const v1::Box& b) { return b.lo_size() > 0 || b.hi_size() > 0; }

absl::StatusOr<Point> ParseCentre(int d, int grid,
                                  const google::protobuf::RepeatedField<uint32_t>& v,
                                  const std::string& field) {
  if (v.size() != d) {
    return BadArg(field, absl::StrCat("has ", v.size(), " coordinates, the mesh has dimension ", d));
  }
  Point c{};
  const uint64_t top = uint64_t{1} << grid;
  for (int k = 0; k < d; ++k) {
    if (v[k] > top) {
      return BadArg(field, absl::StrCat("coordinate ", k + 1, " = ", v[k], " is outside [0, ", top,
                                        "] (the vertex grid ", grid, ")"));
    }
    c[k] = v[k];
  }
  return c;
}

absl::Status CheckLevel(int level, int max, const std::string& field, const std::string& why) {
  if (level < 0 || level > max) {
    return BadArg(field, absl::StrCat("level ", level, " is outside [0, ", max, "] (", why, ")"));
  }
  return absl::OkStatus();
}

absl::StatusOr<ExtractPlan> ParseExtractRequest(const v1::ExtractRequest& r, int d, int grid) {
  ExtractPlan plan;
  switch (r.source()) {
    case v1::EXTRACT_SOURCE_UNSPECIFIED:
    case v1::EXTRACT_SOURCE_DIAMOND: break;
    case v1::EXTRACT_SOURCE_EXPLICIT: plan.from_explicit = true; break;
    default: return BadArg("source", absl::StrCat("unknown value ", r.source()));
  }
  switch (r.vertex_encoding()) {
    case v1::VERTEX_ENCODING_UNSPECIFIED:
    case v1::VERTEX_ENCODING_COORDS: break;
    case v1::VERTEX_ENCODING_PACKED: plan.form = VertexForm::kPacked; break;
    case v1::VERTEX_ENCODING_DIAMONDS: plan.as_diamonds = true; break;
    default: return BadArg("vertex_encoding", absl::StrCat("unknown value ", r.vertex_encoding()));
  }
  if (plan.as_diamonds && plan.from_explicit) {
    return BadArg("vertex_encoding",
                  "DIAMONDS sends diamond records, which source EXPLICIT does not have");
  }
  if (plan.as_diamonds && r.with_values()) {
    return BadArg("vertex_encoding",
                  "DIAMONDS sends diamond records, without per-vertex values; use PACKED or "
                  "COORDS with with_values");
  }
  if (!std::isfinite(r.lod_error()) || r.lod_error() < 0) {
    return BadArg("lod_error", absl::StrCat(r.lod_error(), " is not a finite number >= 0"));
  }
  plan.lod_error = r.lod_error();
  if (plan.lod_error > 0 && plan.from_explicit) {
    return BadArg("lod_error", "a level of detail is extracted from the diamond records, not EXPLICIT");
  }
  if (r.has_box() && HasBox(r.box())) {
    const v1::Box& b = r.box();
    if (b.lo_size() != d || b.hi_size() != d) {
      return BadArg("box", absl::StrCat("lo and hi need ", d, " values each, not ", b.lo_size(),
                                        " and ", b.hi_size()));
    }
    GridBox g;
    const double scale = std::ldexp(1.0, grid);
    for (int k = 0; k < d; ++k) {
      const double lo = b.lo(k), hi = b.hi(k);
      if (!std::isfinite(lo) || !std::isfinite(hi) || lo < 0 || hi > 1 || lo > hi) {
        return BadArg("box", absl::StrCat("axis ", k + 1, ": [", lo, ", ", hi,
                                          "] is not an interval of [0, 1]"));
      }
      const double a = std::ceil(lo * scale), z = std::floor(hi * scale);
      if (a > z) {
        g.lo[k] = 1;
        g.hi[k] = 0;  // empty
      } else {
        g.lo[k] = static_cast<uint32_t>(a);
        g.hi[k] = static_cast<uint32_t>(z);
      }
    }
    plan.box = g;
  }
  return plan;
}

absl::StatusOr<AnswerOptions> ParseAnswerOptions(const v1::RefineRequest& r, size_t server_limit) {
  AnswerOptions o;
  o.counts_only = r.counts_only();
  switch (r.delta_encoding()) {
    case v1::DELTA_ENCODING_UNSPECIFIED:
    case v1::DELTA_ENCODING_SIMPLICES: break;
    case v1::DELTA_ENCODING_DIAMONDS: o.as_diamonds = true; break;
    default: return BadArg("delta_encoding", absl::StrCat("unknown value ", r.delta_encoding()));
  }
  o.max_bytes = r.max_response_bytes() == 0 ? kDefaultAnswerBytes : r.max_response_bytes();
  if (o.max_bytes < kMinAnswerBytes) {
    return BadArg("max_response_bytes", absl::StrCat(r.max_response_bytes(), " is below the least, ",
                                                     kMinAnswerBytes));
  }
  o.max_bytes = std::min(o.max_bytes, std::max(server_limit, kMinAnswerBytes));
  return o;
}

}  // namespace diamesh::server

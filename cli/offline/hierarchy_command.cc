// diamesh hierarchy --dim D --level N --refine-point x1,...,xD [--refine-point ...]
//                   --depth L --out M.diamonds [--json]
//
// Builds a diamond mesh Sigma_d adaptively refined at points: starting from
// the root diamond of the grid of (2^N + 1)^D vertices, for each point x in
// turn, repeatedly refines (with its closure) the unrefined diamond holding
// x until that diamond has bisection depth >= L. Writes the mesh as a
// .diamonds file (family: diamond mesh).
#include <array>
#include <charconv>
#include <cmath>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "core/bisection/diamond.h"
#include "core/encoding/diamond_encoding.h"
#include "core/encoding/diamond_file.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

struct HierarchyFlags {
  int dim = 0;
  int level = 0;
  std::vector<std::string> points;
  int depth = 0;
  std::string out;
  bool json = false;
};

using Coords = std::array<double, kMaxDim>;

// "x1,...,xD" with each x_k a number in [0, 1].
absl::StatusOr<Coords> ParsePoint(int d, const std::string& text) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  auto bad = [&](auto&&... what) {
    return absl::InvalidArgumentError(absl::StrCat("--refine-point '", text, "': ", what...));
  };
  if (static_cast<int>(parts.size()) != d) {
    return bad("expected ", d, " comma-separated coordinates (--dim ", d, "), got ",
               parts.size());
  }
  Coords x{};
  for (int k = 0; k < d; ++k) {
    const std::string s(absl::StripAsciiWhitespace(parts[k]));
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
      return bad("coordinate ", k + 1, " '", s, "' is not a number");
    }
    if (v < 0 || v > 1) return bad("coordinate ", k + 1, " = ", s, " is outside [0, 1]");
    x[k] = v;
  }
  return x;
}

int RunHierarchy(const HierarchyFlags& o) {
  const int d = o.dim;
  if (!IsSupportedDim(d)) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat(
        "--dim ", d, " is outside the supported range [", kMinDim, ", ", kMaxDim, "]")));
  }
  if (o.level < 1 || o.level > MaxGridLevel(d)) {
    return ReportError(absl::InvalidArgumentError(
        absl::StrCat("--level ", o.level, " is outside [1, ", MaxGridLevel(d),
                     "], the supported grid levels for dim ", d)));
  }
  // The finest diamonds (class D-1, scale 0) have depth D*N - 1.
  const int max_depth = d * o.level - 1;
  if (o.depth < 0 || o.depth > max_depth) {
    return ReportError(absl::InvalidArgumentError(absl::StrCat(
        "--depth ", o.depth, " is outside [0, ", max_depth,
        "]: the finest diamonds of a level-", o.level, " grid in dim ", d,
        " have depth D*N - 1 = ", max_depth)));
  }
  std::vector<Coords> points;
  for (const std::string& p : o.points) {
    absl::StatusOr<Coords> x = ParsePoint(d, p);
    if (!x.ok()) return ReportError(x.status());
    points.push_back(*x);
  }
  absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::Create(d, o.level);
  if (!h.ok()) return ReportError(h.status());
  absl::StatusOr<std::unique_ptr<OutputFile>> out = OutputFile::Create(o.out);
  if (!out.ok()) return ReportError(out.status());

  struct PointResult {
    size_t refined;  // diamonds refined for this point
    int depth;       // depth of the leaf holding it at the end
  };
  std::vector<PointResult> results;
  StageProgress progress("hierarchy");
  progress.Stage("refining");
  for (const Coords& x : points) {
    const size_t before = h->num_refined();
    int depth = 0;
    for (;;) {
      const Point c = h->LocateLeaf(x);
      const std::optional<Diamond> dm = Diamond::FromCentre(d, o.level, c);
      if (!dm) {
        return ReportError(absl::InternalError(
            absl::StrCat("LocateLeaf returned (", absl::StrJoin(c.begin(), c.begin() + d, " "),
                         "), no diamond centre")));
      }
      depth = DiamondHierarchy::Depth(*dm);
      if (depth >= o.depth) break;
      if (absl::StatusOr<std::vector<Point>> st = h->Refine(c); !st.ok()) {
        return ReportError(st.status());
      }
    }
    results.push_back({h->num_refined() - before, depth});
  }

  progress.Stage(absl::StrCat("encoding and writing ", o.out));
  DiamondFile file{MeshFamily::kDiamondMesh, h->Encode()};
  const DiamondRecords& r = file.records;
  const int64_t simplices = CountSimplices(r, 0, r.size());
  const std::string bytes = SerializeDiamonds(file);
  (*out)->stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (absl::Status st = (*out)->Commit(); !st.ok()) return ReportError(st);
  progress.Done();

  if (o.json) {
    fmt::print(
        StatusOut(), "{{\"dim\": {}, \"level\": {}, \"depth\": {}, \"points\": {}, \"refined\": {}, "
        "\"diamonds\": {}, \"simplices\": {}, \"file_bytes\": {}}}\n",
        d, o.level, o.depth, points.size(), h->num_refined(), r.size(), simplices,
        bytes.size());
    return kExitOk;
  }
  fmt::print(StatusOut(), "dim {}, grid level {} ({}^{} vertices), target depth {} (max {})\n", d,
             o.level, (int64_t{1} << o.level) + 1, d, o.depth, max_depth);
  for (size_t i = 0; i < points.size(); ++i) {
    fmt::print(StatusOut(), "point {:<24} refined {} diamonds, leaf depth {}\n",
               absl::StrCat("(", absl::StrJoin(points[i].begin(), points[i].begin() + d, ", "),
                            "):"),
               results[i].refined, results[i].depth);
  }
  fmt::print(StatusOut(), "refined diamonds: {}\n", h->num_refined());
  fmt::print(StatusOut(), "records:          {} (diamonds with simplices)\n", r.size());
  fmt::print(StatusOut(), "simplices:        {}\n", simplices);
  fmt::print(StatusOut(), "wrote {} ({} bytes)\n", o.out, bytes.size());
  return kExitOk;
}

}  // namespace

Command AddHierarchyCommand(CLI::App& app) {
  auto o = std::make_shared<HierarchyFlags>();
  CLI::App* sub = app.add_subcommand(
      "hierarchy",
      "Refine a hierarchy of diamonds at points and write its diamond mesh (.diamonds)");
  sub->add_option("--dim", o->dim, "dimension D, 2..6")->required();
  sub->add_option("--level", o->level, "grid level N: (2^N + 1)^D vertices")->required();
  sub->add_option("--refine-point", o->points,
                  "x1,...,xD in [0,1]^D; repeat it to refine at several points in turn")
      ->required()
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--depth", o->depth,
                  "refine until the diamond holding each point has depth >= L "
                  "(0..D*N-1)")
      ->required();
  sub->add_option("--out", o->out, "output .diamonds file")->required();
  sub->add_flag("--json", o->json, "print the figures as one JSON object");
  return {sub, [o] { return RunHierarchy(*o); }};
}

}  // namespace diamesh::cli

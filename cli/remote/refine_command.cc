// diamesh refine --name N [requests as flags | --requests FILE] [server flags]
//
// Requests from flags, in command-line order:
//   --point X,Y,Z        refine the cell holding the point (in [0,1]^d) ...
//   --box LO..,HI..      ... or every cell meeting the box ...
//   --level L            ... to level L: completes every --point and --box
//                        given since the previous --level
//   --diamond C1,C2,C3   refine the diamond centred there (grid coordinates)
//   --coarsen C1,C2,C3   coarsen that diamond
//   --error EPS          refine until the interpolation error is below EPS
//   --relative           EPS of every --error is relative to the field's range
// or from a file (--requests FILE, '-' for stdin), in the format of
// ParseRefineRequests (server_commands.h):
//   point X_1 .. X_d level L
//   diamond C_1 .. C_d
//   coarsen C_1 .. C_d
//   box LO_1 .. LO_d HI_1 .. HI_d level L
//   error EPS [relative] [box LO_1 .. LO_d HI_1 .. HI_d]
//   # a comment (also after a request)
// Request ids are 1, 2, ... in order. Prints one line per response:
//   ID OK version V removed R added A simplices S
//   ID CODE_NAME version V: message
// Exit 1 if some request failed, 3 if the stream itself failed.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "cli/progress.h"
#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {

namespace v1 = client::v1;

namespace {

absl::string_view AbslView(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// A line's fields, with a cursor.
struct Fields {
  std::vector<std::string> f;
  size_t i = 0;
  bool done() const { return i >= f.size(); }
  bool IsNumber() const {
    double v;
    return !done() && absl::SimpleAtod(f[i], &v);
  }
};

}  // namespace

absl::StatusOr<std::vector<v1::RefineRequest>> ParseRefineRequests(std::string_view text,
                                                                   std::string_view source,
                                                                   const std::string& mesh) {
  std::vector<v1::RefineRequest> out;
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(AbslView(text), '\n')) {
    ++line_no;
    auto bad = [&](auto&&... parts) {
      return absl::InvalidArgumentError(
          absl::StrCat(AbslView(source), ":", line_no, ": ", parts...));
    };
    if (const size_t hash = line.find('#'); hash != absl::string_view::npos) {
      line = line.substr(0, hash);
    }
    Fields in;
    for (absl::string_view w : absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty())) {
      in.f.emplace_back(w);
    }
    if (in.done()) continue;
    // Numbers up to the next word (or the end).
    auto numbers = [&](std::vector<double>& v) -> bool {
      while (!in.done() && in.IsNumber()) {
        double x;
        absl::SimpleAtod(in.f[in.i], &x);
        if (!std::isfinite(x)) return false;
        v.push_back(x);
        ++in.i;
      }
      return true;
    };
    auto level = [&](int& l) -> absl::Status {
      if (in.done() || in.f[in.i] != "level") return bad("expected 'level L'");
      ++in.i;
      if (in.done() || !absl::SimpleAtoi(in.f[in.i], &l)) {
        return bad("expected an integer after 'level'");
      }
      ++in.i;
      return absl::OkStatus();
    };
    auto box = [&](v1::Box* b) -> absl::Status {
      std::vector<double> v;
      if (!numbers(v)) return bad("box: a coordinate is not finite");
      if (v.empty() || v.size() % 2) {
        return bad("box: ", v.size(), " numbers; expected LO_1 .. LO_d HI_1 .. HI_d");
      }
      for (size_t k = 0; k < v.size() / 2; ++k) {
        b->add_lo(v[k]);
        b->add_hi(v[v.size() / 2 + k]);
      }
      return absl::OkStatus();
    };
    auto centre = [&](v1::DiamondRef* ref) -> absl::Status {
      if (in.done()) return bad("expected the centre's coordinates");
      while (!in.done()) {
        uint32_t c;
        if (!absl::SimpleAtoi(in.f[in.i], &c)) {
          return bad("'", in.f[in.i], "' is not a grid coordinate (an integer >= 0)");
        }
        ref->add_centre(c);
        ++in.i;
      }
      return absl::OkStatus();
    };
    v1::RefineRequest r;
    r.set_name(mesh);
    r.set_request_id(out.size() + 1);
    const std::string op = in.f[in.i++];
    absl::Status st;
    if (op == "point") {
      std::vector<double> v;
      if (!numbers(v)) return bad("point: a coordinate is not finite");
      if (v.empty()) return bad("point: expected X_1 .. X_d");
      v1::RefinePoint* p = r.mutable_refine_point();
      for (double x : v) p->add_point(x);
      int l = 0;
      st = level(l);
      p->set_level(l);
    } else if (op == "diamond") {
      st = centre(r.mutable_refine_diamond());
    } else if (op == "coarsen") {
      st = centre(r.mutable_coarsen_diamond());
    } else if (op == "box") {
      v1::RefineBox* b = r.mutable_refine_box();
      st = box(b->mutable_box());
      int l = 0;
      if (st.ok()) st = level(l);
      b->set_level(l);
    } else if (op == "error") {
      v1::RefineToError* e = r.mutable_refine_to_error();
      double eps;
      if (in.done() || !absl::SimpleAtod(in.f[in.i], &eps) || !std::isfinite(eps)) {
        return bad("error: expected EPS");
      }
      ++in.i;
      e->set_epsilon(eps);
      while (st.ok() && !in.done()) {
        if (in.f[in.i] == "relative" && !e->relative()) {
          e->set_relative(true);
          ++in.i;
        } else if (in.f[in.i] == "box" && !e->has_box()) {
          ++in.i;
          st = box(e->mutable_box());
        } else {
          break;
        }
      }
    } else {
      return bad("unknown request '", op, "': expected point, diamond, coarsen, box or error");
    }
    if (!st.ok()) return st;
    if (!in.done()) return bad("unexpected '", in.f[in.i], "'");
    out.push_back(std::move(r));
  }
  return out;
}

namespace {

struct RefineFlags {
  ServerFlags server;
  std::string name;
  std::string requests;
  std::vector<std::string> point, box, diamond, coarsen;
  std::vector<int> level;
  std::vector<double> error;
  bool relative = false;
  bool quiet = false;
  bool counts_only = false;
  // The options, to rebuild the command-line order.
  CLI::Option *o_point, *o_box, *o_diamond, *o_coarsen, *o_level, *o_error;
};

absl::StatusOr<std::vector<v1::RefineRequest>> RequestsFromFlags(const RefineFlags& o,
                                                                 const CLI::App& sub) {
  std::vector<v1::RefineRequest> out;
  std::vector<size_t> pending;  // points and boxes waiting for --level
  size_t ip = 0, ib = 0, id = 0, ic = 0, il = 0, ie = 0;
  auto add = [&](v1::RefineRequest r) {
    r.set_name(o.name);
    r.set_request_id(out.size() + 1);
    out.push_back(std::move(r));
  };
  for (const CLI::Option* opt : sub.parse_order()) {
    v1::RefineRequest r;
    if (opt == o.o_point) {
      absl::StatusOr<std::vector<double>> v = ParseDoubleList(o.point.at(ip++), "--point");
      if (!v.ok()) return v.status();
      for (double x : *v) r.mutable_refine_point()->add_point(x);
      pending.push_back(out.size());
      add(std::move(r));
    } else if (opt == o.o_box) {
      absl::StatusOr<v1::Box> b = ParseBox(o.box.at(ib++), "--box");
      if (!b.ok()) return b.status();
      *r.mutable_refine_box()->mutable_box() = *b;
      pending.push_back(out.size());
      add(std::move(r));
    } else if (opt == o.o_diamond || opt == o.o_coarsen) {
      const bool refine = opt == o.o_diamond;
      absl::StatusOr<std::vector<uint32_t>> c =
          refine ? ParseUintList(o.diamond.at(id++), "--diamond")
                 : ParseUintList(o.coarsen.at(ic++), "--coarsen");
      if (!c.ok()) return c.status();
      v1::DiamondRef* ref = refine ? r.mutable_refine_diamond() : r.mutable_coarsen_diamond();
      for (uint32_t x : *c) ref->add_centre(x);
      add(std::move(r));
    } else if (opt == o.o_level) {
      const int l = o.level.at(il++);
      if (pending.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat("--level ", l, " follows no --point or --box"));
      }
      for (size_t i : pending) {
        if (out[i].has_refine_point()) out[i].mutable_refine_point()->set_level(l);
        if (out[i].has_refine_box()) out[i].mutable_refine_box()->set_level(l);
      }
      pending.clear();
    } else if (opt == o.o_error) {
      r.mutable_refine_to_error()->set_epsilon(o.error.at(ie++));
      r.mutable_refine_to_error()->set_relative(o.relative);
      add(std::move(r));
    }
  }
  if (!pending.empty()) {
    return absl::InvalidArgumentError("every --point and --box needs a --level after it");
  }
  if (o.relative && ie == 0) return absl::InvalidArgumentError("--relative needs --error");
  return out;
}

size_t CountSimplices(const v1::Simplices& s) {
  const int per = (s.dim() + 1) * s.dim();
  return per ? s.coords_size() / per : 0;
}

int RunRefine(const RefineFlags& o, const CLI::App& sub) {
  const bool from_flags = !o.point.empty() || !o.box.empty() || !o.diamond.empty() ||
                          !o.coarsen.empty() || !o.error.empty() || !o.level.empty();
  if (from_flags == !o.requests.empty()) {
    return ReportLocalError(absl::InvalidArgumentError(
        from_flags ? "give the requests either as flags or with --requests FILE, not both"
                   : "no requests: give --point/--box with --level, --diamond, --coarsen, "
                     "--error, or --requests FILE"));
  }
  absl::StatusOr<std::vector<v1::RefineRequest>> requests;
  if (from_flags) {
    requests = RequestsFromFlags(o, sub);
  } else {
    std::string text;
    if (o.requests == "-") {
      text.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
    } else {
      std::ifstream in(o.requests, std::ios::binary);
      if (!in) {
        return ReportLocalError(
            absl::NotFoundError(absl::StrCat("cannot open '", o.requests, "'")));
      }
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    requests = ParseRefineRequests(text, o.requests == "-" ? "<stdin>" : o.requests, o.name);
  }
  if (!requests.ok()) return ReportLocalError(requests.status());
  for (v1::RefineRequest& r : *requests) r.set_counts_only(o.counts_only);
  if (requests->empty()) {
    return ReportLocalError(absl::InvalidArgumentError(
        absl::StrCat("'", o.requests, "' holds no requests")));
  }
  absl::StatusOr<client::MeshClient> c = ConnectWithFlags(o.server);
  if (!c.ok()) return ReportLocalError(c.status());
  std::unique_ptr<client::RefineSession> session = c->Refine();
  std::thread writer([&] {
    for (const v1::RefineRequest& r : *requests) {
      if (!session->Send(r)) return;
    }
    session->WritesDone();
  });
  size_t answered = 0, failed = 0;
  v1::RefineResponse resp;
  // Without --quiet the answers' lines are the progress.
  Progress progress("refine: answered", o.quiet ? -1 : 0);
  while (session->Read(&resp)) {
    ++answered;
    progress.Update(answered, requests->size());
    const absl::Status st = client::RequestStatusToAbsl(resp.status());
    if (st.ok()) {
      if (!o.quiet && o.counts_only) {
        fmt::print("{} OK version {} simplices {}\n", resp.request_id(), resp.version(),
                   resp.counts().simplices());
      } else if (!o.quiet) {
        fmt::print("{} OK version {} removed {} added {} simplices {}\n", resp.request_id(),
                   resp.version(), CountSimplices(resp.removed()),
                   CountSimplices(resp.added()), resp.counts().simplices());
      }
    } else {
      ++failed;
      std::string message(st.message());
      for (char& ch : message) {
        if (ch == '\n') ch = ' ';
      }
      fmt::print("{} {} version {}: {}\n", resp.request_id(),
                 absl::StatusCodeToString(st.code()), resp.version(), message);
    }
    std::fflush(stdout);
  }
  progress.Done();
  writer.join();
  if (absl::Status st = session->Finish(); !st.ok()) return ReportRpcError(st);
  if (answered != requests->size()) {
    return ReportRpcError(absl::InternalError(absl::StrCat(
        "the server answered ", answered, " of ", requests->size(), " requests")));
  }
  if (failed) {
    fmt::print(stderr, "diamesh: {} of {} requests failed\n", failed, answered);
    return kExitCheckFailed;
  }
  return kExitOk;
}

}  // namespace

Command AddRefineCommand(CLI::App& app) {
  auto o = std::make_shared<RefineFlags>();
  CLI::App* sub = app.add_subcommand(
      "refine",
      "Stream refinement requests to a mesh; one line per response.\n"
      "Request file format (--requests FILE, one per line, '#' comments):\n"
      "  point X_1 .. X_d level L                  refine the cell holding a point\n"
      "  diamond C_1 .. C_d                        refine a diamond by its centre\n"
      "  coarsen C_1 .. C_d                        coarsen a diamond\n"
      "  box LO_1 .. LO_d HI_1 .. HI_d level L     refine every cell meeting a box\n"
      "  error EPS [relative] [box LO.. HI..]      refine to an interpolation error\n"
      "Output: 'ID OK version V removed R added A simplices S' or\n"
      "'ID CODE version V: message'. Exit 1 if a request failed, 3 on an RPC error.");
  sub->add_option("--name", o->name, "the mesh")->required();
  sub->add_option("--requests", o->requests, "a request file ('-': stdin)");
  o->o_point = sub->add_option("--point", o->point, "X,Y,Z in [0,1]^d (needs --level)")
                   ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->o_box = sub->add_option("--box", o->box, "lo_1,..,lo_d,hi_1,..,hi_d (needs --level)")
                 ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->o_level = sub->add_option("--level", o->level,
                               "the level for the preceding --point and --box flags")
                   ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->o_diamond = sub->add_option("--diamond", o->diamond,
                                 "refine the diamond with this centre (grid coordinates)")
                     ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->o_coarsen = sub->add_option("--coarsen", o->coarsen,
                                 "coarsen the diamond with this centre (grid coordinates)")
                     ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->o_error = sub->add_option("--error", o->error, "refine until the error is below EPS")
                   ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_flag("--relative", o->relative, "--error values relative to the field's range");
  sub->add_flag("--quiet", o->quiet, "print only the failed requests");
  sub->add_flag("--counts-only", o->counts_only,
                "answers without the removed and added simplices (the mesh is read by "
                "extract)");
  AddServerFlags(sub, o->server);
  return {sub, [o, sub] { return RunRefine(*o, *sub); }};
}

}  // namespace diamesh::cli

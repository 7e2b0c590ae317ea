#include "store/cube_page.h"

#include "absl/strings/str_cat.h"

namespace diamesh::server {
namespace {

absl::Status CheckGeometry(int d, int N, int p) {
  if (!IsSupportedDim(d) || N < 1 || N > MaxLevel(d) || p < 1 || p > N) {
    return absl::InvalidArgumentError(
        absl::StrCat("cube page: no geometry d = ", d, ", N = ", N, ", p = ", p));
  }
  return absl::OkStatus();
}

class BitWriter {
 public:
  explicit BitWriter(std::string& s) : s_(s) {}
  void Put(bool bit) {
    if (used_ == 8) {
      s_.push_back(0);
      used_ = 0;
    }
    if (bit) s_.back() = static_cast<char>(static_cast<uint8_t>(s_.back()) | (1u << used_));
    ++used_;
  }

 private:
  std::string& s_;
  int used_ = 8;
};

class BitReader {
 public:
  BitReader(const uint8_t* p, const uint8_t* end) : p_(p), end_(end) {}
  // false when the bits are used up.
  bool Get(bool& bit) {
    if (used_ == 8) {
      if (p_ == end_) return false;
      byte_ = *p_++;
      used_ = 0;
    }
    bit = (byte_ >> used_++) & 1u;
    return true;
  }
  // Every byte read, and the unused bits of the last one 0.
  bool AtCleanEnd() const { return p_ == end_ && (used_ == 8 || (byte_ >> used_) == 0); }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
  uint8_t byte_ = 0;
  int used_ = 8;
};

struct Encoder {
  int d, N;
  std::span<const Cube> cubes;
  size_t next = 0;
  BitWriter bits;

  // The subtree of the node of `level` whose Morton code is `code`.
  bool Node(int level, uint64_t code) {
    if (next == cubes.size()) return false;  // a gap at the end
    const Cube& c = cubes[next];
    if (c.level < level) return false;  // overlaps the node's first leaf
    if (c.level == level) {
      if (AnchorKey(d, N, c) != code << (d * (N - level))) return false;  // a gap
      if (level < N) bits.Put(false);
      ++next;
      return true;
    }
    bits.Put(true);
    for (uint64_t j = 0; j < (uint64_t{1} << d); ++j) {
      if (!Node(level + 1, (code << d) | j)) return false;
    }
    return true;
  }
};

struct Decoder {
  int d, N;
  BitReader bits;
  std::vector<Cube>& out;
  const char* why = nullptr;

  bool Node(int level, uint64_t code) {
    bool split = false;
    if (level < N && !bits.Get(split)) {
      why = "bits missing";
      return false;
    }
    if (!split) {
      out.push_back(Cube{level, MortonDecode(d, level, code)});
      return true;
    }
    for (uint64_t j = 0; j < (uint64_t{1} << d); ++j) {
      if (!Node(level + 1, (code << d) | j)) return false;
    }
    return true;
  }
};

}  // namespace

absl::StatusOr<std::string> EncodeCubePage(int d, int N, int p, uint64_t page,
                                           std::span<const Cube> cubes) {
  if (absl::Status st = CheckGeometry(d, N, p); !st.ok()) return st;
  auto bad = [&](std::string_view why) {
    return absl::InvalidArgumentError(absl::StrCat("cube page ", page, ": ", std::string(why)));
  };
  if (CubePageOf(d, p, page) != page || (page >> (d * N)) != 0) return bad("key off the page grid");
  if (cubes.empty()) return bad("no leaves");
  for (const Cube& c : cubes) {
    if (c.level < 0 || c.level > N) return bad(absl::StrCat("a leaf of level ", c.level));
    for (int k = 0; k < kMaxDim; ++k) {
      if (k >= d ? c.pos[k] != 0 : (c.pos[k] >> c.level) != 0) return bad("a leaf off its level's grid");
    }
  }
  const int root = N - p;
  std::string s;
  s.push_back(static_cast<char>(kCubePageFormat));
  const Cube& first = cubes.front();
  if (first.level < root) {
    if (cubes.size() != 1 || AnchorKey(d, N, first) != page) {
      return bad("a leaf larger than the page must be its only one, anchored at the page key");
    }
    s.push_back(static_cast<char>(first.level));
    return s;
  }
  s.push_back(static_cast<char>(root));
  Encoder enc{d, N, cubes, 0, BitWriter(s)};
  if (!enc.Node(root, page >> (d * p)) || enc.next != cubes.size()) {
    return bad("the leaves do not tile the page's root cube in Morton order");
  }
  return s;
}

absl::Status DecodeCubePage(int d, int N, int p, uint64_t page, std::string_view value,
                            std::vector<Cube>& out) {
  if (absl::Status st = CheckGeometry(d, N, p); !st.ok()) return st;
  auto bad = [&](std::string_view why) {
    return absl::DataLossError(absl::StrCat("corrupt record: cube page ", page, ": ", std::string(why)));
  };
  if (CubePageOf(d, p, page) != page || (page >> (d * N)) != 0) return bad("key off the page grid");
  const auto* v = reinterpret_cast<const uint8_t*>(value.data());
  if (value.size() < 2) return bad("too short");
  if (v[0] != kCubePageFormat) return bad(absl::StrCat("format ", v[0], ", not ", kCubePageFormat));
  const int root = N - p;
  const int r = v[1];
  if (r > root) return bad(absl::StrCat("root level ", r, " > ", root));
  if (r < root) {
    if (value.size() != 2) return bad("bytes after a single leaf");
    const int shift = d * (N - r);
    if (shift < 64 && (page & ((uint64_t{1} << shift) - 1)) != 0) {
      return bad(absl::StrCat("a leaf of level ", r, " not aligned with the page key"));
    }
    out.push_back(Cube{r, MortonDecode(d, r, shift >= 64 ? 0 : page >> shift)});
    return absl::OkStatus();
  }
  Decoder dec{d, N, BitReader(v + 2, v + value.size()), out};
  if (!dec.Node(root, page >> (d * p))) return bad(dec.why);
  if (!dec.bits.AtCleanEnd()) return bad("bits or bytes left over");
  return absl::OkStatus();
}

}  // namespace diamesh::server

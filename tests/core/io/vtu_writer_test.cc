#include "core/io/vtu_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"

namespace diamesh {
namespace {

using ::testing::HasSubstr;

// A minimal reader for the files WriteVtu writes, in each encoding: the
// XML head, then appended arrays (raw: a UInt64 byte count and the bytes;
// zlib: VTK's block header and the blocks), or ASCII values inline.
class VtuFile {
 public:
  explicit VtuFile(std::string text) : text_(std::move(text)) {
    const std::string marker = "<AppendedData encoding=\"raw\">\n   _";
    const size_t at = text_.find(marker);
    ascii_ = at == std::string::npos;
    head_ = ascii_ ? text_ : text_.substr(0, at);
    data_ = ascii_ ? 0 : at + marker.size();
    zlib_ = head_.find("compressor=\"vtkZLibDataCompressor\"") != std::string::npos;
    EXPECT_TRUE(text_.ends_with(ascii_ ? "</UnstructuredGrid>\n</VTKFile>\n"
                                       : "\n  </AppendedData>\n</VTKFile>\n"));
  }
  const std::string& head() const { return head_; }
  bool zlib() const { return zlib_; }
  bool ascii() const { return ascii_; }

  uint64_t Attribute(const std::string& name) const {
    const std::string v = Value(head_, 0, head_.size(), name);
    EXPECT_FALSE(v.empty()) << name;
    return v.empty() ? 0 : std::stoull(v);
  }
  bool HasArray(const std::string& name) const {
    return head_.find("Name=\"" + name + "\"") != std::string::npos;
  }
  std::string TypeOf(const std::string& name) const {
    const std::string v = ArrayAttribute(name, "type");
    EXPECT_FALSE(v.empty()) << name;
    return v;
  }
  // The array's values, converted to T.
  template <typename T>
  std::vector<T> Array(const std::string& name) const {
    const std::string type = TypeOf(name);
    std::vector<T> out;
    if (ascii_) {
      const size_t tag = head_.find("Name=\"" + name + "\"");
      const size_t begin = head_.find('>', tag) + 1, end = head_.find("</DataArray>", begin);
      std::istringstream in(head_.substr(begin, end - begin));
      double v;
      while (in >> v) out.push_back(static_cast<T>(v));
      return out;
    }
    const std::string bytes = Bytes(name);
    const size_t size = type == "Float64" || type == "Int64" ? 8 : type == "Int32" || type == "Float32" ? 4 : 1;
    EXPECT_EQ(bytes.size() % size, 0u);
    for (size_t i = 0; i + size <= bytes.size(); i += size) {
      const char* p = bytes.data() + i;
      if (type == "Float64") {
        double v;
        std::memcpy(&v, p, 8);
        out.push_back(static_cast<T>(v));
      } else if (type == "Float32") {
        float v;
        std::memcpy(&v, p, 4);
        out.push_back(static_cast<T>(v));
      } else if (type == "Int64") {
        int64_t v;
        std::memcpy(&v, p, 8);
        out.push_back(static_cast<T>(v));
      } else if (type == "Int32") {
        int32_t v;
        std::memcpy(&v, p, 4);
        out.push_back(static_cast<T>(v));
      } else {
        out.push_back(static_cast<T>(static_cast<uint8_t>(*p)));
      }
    }
    return out;
  }

 private:
  // An appended array's bytes, uncompressed.
  std::string Bytes(const std::string& name) const {
    const std::string offset = ArrayAttribute(name, "offset");
    EXPECT_FALSE(offset.empty()) << name;
    if (offset.empty()) return "";
    size_t at = data_ + std::stoull(offset);
    auto u64 = [&](size_t i) {
      uint64_t v = 0;
      EXPECT_LE(i + 8, text_.size());
      if (i + 8 <= text_.size()) std::memcpy(&v, text_.data() + i, 8);
      return v;
    };
    if (!zlib_) {
      const uint64_t bytes = u64(at);
      EXPECT_LE(at + 8 + bytes, text_.size());
      return text_.substr(at + 8, bytes);
    }
    const uint64_t blocks = u64(at), block = u64(at + 8), last = u64(at + 16);
    size_t p = at + 24 + 8 * blocks;
    std::string out;
    for (uint64_t b = 0; b < blocks; ++b) {
      const uint64_t csize = u64(at + 24 + 8 * b);
      const uint64_t want = b + 1 == blocks && last != 0 ? last : block;
      std::string raw(want, '\0');
      uLongf n = static_cast<uLongf>(want);
      EXPECT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &n,
                           reinterpret_cast<const Bytef*>(text_.data() + p), csize),
                Z_OK);
      EXPECT_EQ(n, want);
      out += raw;
      p += csize;
    }
    return out;
  }

 private:
  // The value of the first ` attr="..."` in text[from, to), or "".
  static std::string Value(const std::string& text, size_t from, size_t to,
                           const std::string& attr) {
    const std::string needle = " " + attr + "=\"";
    const size_t at = text.find(needle, from);
    if (at == std::string::npos || at >= to) return "";
    const size_t begin = at + needle.size(), end = text.find('"', begin);
    return end == std::string::npos || end > to ? "" : text.substr(begin, end - begin);
  }
  // attr of the element (tag) that has Name="name", or "".
  std::string ArrayAttribute(const std::string& name, const std::string& attr) const {
    const size_t at = head_.find("Name=\"" + name + "\"");
    if (at == std::string::npos) return "";
    const size_t begin = head_.rfind('<', at), end = head_.find('>', at);
    if (begin == std::string::npos || end == std::string::npos) return "";
    return Value(head_, begin, end, attr);
  }

  std::string text_;
  std::string head_;
  size_t data_ = 0;
  bool ascii_ = false, zlib_ = false;
};

SimplexMesh Triangulated(int d) {
  absl::StatusOr<CubeMesh> gen = GenerateCubeMesh(d, GeneratorKind::kPoint, d == 2 ? 6 : 4);
  EXPECT_TRUE(gen.ok());
  absl::StatusOr<SimplexMesh> mesh = Triangulate(Balance(*gen, Connectivity::kEdge));
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *mesh;
}

// (dim, encoding)
class VtuDims : public ::testing::TestWithParam<std::tuple<int, VtuOptions::Encoding>> {
 protected:
  int dim() const { return std::get<0>(GetParam()); }
  VtuOptions options() const {
    VtuOptions o;
    o.encoding = std::get<1>(GetParam());
    return o;
  }
};

TEST_P(VtuDims, SimplexMeshRoundTrip) {
  const int d = dim();
  const SimplexMesh mesh = Triangulated(d);
  ASSERT_FALSE(mesh.level.empty());
  std::vector<float> values(mesh.num_vertices());
  for (size_t v = 0; v < values.size(); ++v) values[v] = 0.25f * static_cast<float>(v) - 3.0f;
  std::ostringstream out;
  ASSERT_TRUE(WriteVtu(mesh, out, &values, options()).ok());
  const VtuFile vtu(out.str());
  EXPECT_EQ(vtu.zlib(), options().encoding == VtuOptions::Encoding::kZlib);
  EXPECT_EQ(vtu.ascii(), options().encoding == VtuOptions::Encoding::kAscii);
  EXPECT_EQ(vtu.Array<float>("value"), values);
  EXPECT_THAT(vtu.head(), HasSubstr("<VTKFile type=\"UnstructuredGrid\""));
  EXPECT_EQ(vtu.Attribute("NumberOfPoints"), mesh.num_vertices());
  EXPECT_EQ(vtu.Attribute("NumberOfCells"), mesh.num_simplices());
  const std::vector<double> points = vtu.Array<double>("Points");
  ASSERT_EQ(points.size(), 3 * mesh.num_vertices());
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) {
      const double want = k < d ? std::ldexp(mesh.coords[v * d + k], -mesh.grid) : 0.0;
      ASSERT_EQ(points[3 * v + k], want) << v << " " << k;
    }
  }
  EXPECT_EQ(vtu.TypeOf("connectivity"), "Int32");
  const std::vector<uint32_t> conn = vtu.Array<uint32_t>("connectivity");
  EXPECT_EQ(conn, mesh.simplices);
  const std::vector<uint64_t> offsets = vtu.Array<uint64_t>("offsets");
  ASSERT_EQ(offsets.size(), mesh.num_simplices());
  EXPECT_EQ(offsets.back(), mesh.simplices.size());
  const std::vector<int> types = vtu.Array<int>("types");
  EXPECT_EQ(std::set<int>(types.begin(), types.end()), std::set<int>{d == 2 ? 5 : 10});
  EXPECT_EQ(vtu.TypeOf("level"), "UInt8");
  EXPECT_EQ(vtu.Array<uint8_t>("level"), mesh.level);
  EXPECT_EQ(vtu.Array<uint8_t>("diamond_class"), mesh.diamond_class);
}

TEST_P(VtuDims, CellDataOnlyWhenPresent) {
  SimplexMesh mesh = Triangulated(dim());
  mesh.level.clear();
  mesh.diamond_class.clear();
  std::ostringstream out;
  ASSERT_TRUE(WriteVtu(mesh, out, nullptr, options()).ok());
  const VtuFile vtu(out.str());
  EXPECT_FALSE(vtu.HasArray("level"));
  EXPECT_FALSE(vtu.HasArray("diamond_class"));
  EXPECT_EQ(vtu.Array<uint32_t>("connectivity"), mesh.simplices);
}

TEST_P(VtuDims, CubeMesh) {
  const int d = dim();
  absl::StatusOr<CubeMesh> gen = GenerateCubeMesh(d, GeneratorKind::kPoint, 4);
  ASSERT_TRUE(gen.ok());
  const CubeMesh cubes = Balance(*gen, Connectivity::kEdge);
  std::ostringstream out;
  ASSERT_TRUE(WriteCubesVtu(cubes, out, {}, options()).ok());
  const VtuFile vtu(out.str());
  const size_t n = cubes.cubes.size();
  EXPECT_EQ(vtu.Attribute("NumberOfCells"), n);
  const std::vector<double> points = vtu.Array<double>("Points");
  const std::vector<uint32_t> conn = vtu.Array<uint32_t>("connectivity");
  const int corners = 1 << d;
  ASSERT_EQ(conn.size(), n * corners);
  EXPECT_EQ(points.size(), 3 * vtu.Attribute("NumberOfPoints"));
  const int grid = MaxLevelOf(cubes);
  // VTK_QUAD and VTK_HEXAHEDRON go round each face: (0,0), (1,0), (1,1),
  // (0,1), then the same at z = 1.
  const int around[8] = {0, 1, 3, 2, 4, 5, 7, 6};
  for (size_t c = 0; c < n; ++c) {
    for (int j = 0; j < corners; ++j) {
      const Point p = CubeCorner(d, grid, cubes.cubes[c], around[j]);
      for (int k = 0; k < d; ++k) {
        ASSERT_EQ(points[3 * conn[c * corners + j] + k], std::ldexp(p[k], -grid));
      }
    }
  }
  const std::vector<int> types = vtu.Array<int>("types");
  EXPECT_EQ(std::set<int>(types.begin(), types.end()), std::set<int>{d == 2 ? 9 : 12});
  const std::vector<int> level = vtu.Array<int>("level");
  ASSERT_EQ(level.size(), n);
  for (size_t c = 0; c < n; ++c) EXPECT_EQ(level[c], cubes.cubes[c].level);
}

INSTANTIATE_TEST_SUITE_P(D, VtuDims,
                         ::testing::Combine(::testing::Values(2, 3),
                                            ::testing::Values(VtuOptions::Encoding::kZlib,
                                                              VtuOptions::Encoding::kRaw,
                                                              VtuOptions::Encoding::kAscii)));

// Compressed, a mesh's file is a fraction of the raw one.
TEST(VtuWriter, ZlibIsSmallerThanRaw) {
  const SimplexMesh mesh = Triangulated(3);
  std::ostringstream zlib, raw;
  VtuOptions o;
  ASSERT_TRUE(WriteVtu(mesh, zlib).ok());
  o.encoding = VtuOptions::Encoding::kRaw;
  ASSERT_TRUE(WriteVtu(mesh, raw, nullptr, o).ok());
  EXPECT_LT(zlib.str().size() * 2, raw.str().size()) << zlib.str().size() << " " << raw.str().size();
}

TEST(VtuWriter, OtherDimsAreInvalid) {
  for (int d : {4, 5}) {
    SimplexMesh mesh;
    mesh.dim = d;
    mesh.grid = 1;
    std::ostringstream out;
    absl::Status st = WriteVtu(mesh, out);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(st.message(), HasSubstr("dim " + std::to_string(d)));
    EXPECT_TRUE(out.str().empty());
    absl::StatusOr<CubeMesh> cubes = GenerateCubeMesh(d, GeneratorKind::kUniform, 1);
    ASSERT_TRUE(cubes.ok());
    EXPECT_EQ(WriteCubesVtu(*cubes, out).code(), absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(out.str().empty());
  }
}

TEST(VtuWriter, InconsistentCellData) {
  SimplexMesh mesh = Triangulated(2);
  mesh.level.pop_back();
  std::ostringstream out;
  absl::Status st = WriteVtu(mesh, out);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("level"));
}

TEST(VtuWriter, StreamFailureIsDataLoss) {
  std::ostringstream out;
  out.setstate(std::ios::badbit);
  EXPECT_EQ(WriteVtu(Triangulated(2), out).code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace diamesh

// Fast text and binary output: formats into a large buffer (std::to_chars)
// and hands it to the stream in big chunks, instead of one `<<` per number.
#ifndef DIAMESH_CORE_IO_CHUNK_WRITER_H_
#define DIAMESH_CORE_IO_CHUNK_WRITER_H_

#include <charconv>
#include <cstdint>
#include <cstring>
#include <ostream>
#include <string_view>
#include <vector>

namespace diamesh {

class ChunkWriter {
 public:
  // [out] os: receives the bytes in chunks of about `capacity`; must outlive
  // the writer. The caller checks os's state after Flush().
  explicit ChunkWriter(std::ostream& os, size_t capacity = size_t{1} << 20)
      : os_(os), buf_(capacity + kSlack) {}
  ChunkWriter(const ChunkWriter&) = delete;
  ChunkWriter& operator=(const ChunkWriter&) = delete;
  ~ChunkWriter() { Flush(); }

  void Append(std::string_view s) { AppendBytes(s.data(), s.size()); }
  void AppendChar(char c) {
    Reserve(1);
    buf_[n_++] = c;
  }
  // Decimal, no padding.
  void AppendUint(uint64_t v) {
    Reserve(20);
    n_ = static_cast<size_t>(
        std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v).ptr -
        buf_.data());
  }
  void AppendInt(int64_t v) {
    Reserve(21);
    n_ = static_cast<size_t>(
        std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v).ptr -
        buf_.data());
  }
  // Shortest text that reads back to the same value.
  template <typename F>
  void AppendFloat(F v) {
    Reserve(32);
    n_ = static_cast<size_t>(
        std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v).ptr - buf_.data());
  }
  void AppendBytes(const void* data, size_t size) {
    if (size > kSlack) {
      Flush();
      os_.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
      return;
    }
    Reserve(size);
    std::memcpy(buf_.data() + n_, data, size);
    n_ += size;
  }
  // The bytes of a trivially copyable value, in the host's byte order.
  template <typename T>
  void AppendRaw(const T& v) {
    AppendBytes(&v, sizeof(T));
  }

  void Flush() {
    if (n_ > 0) os_.write(buf_.data(), static_cast<std::streamsize>(n_));
    n_ = 0;
  }

 private:
  static constexpr size_t kSlack = 256;
  // Makes room for `size` <= kSlack more bytes.
  void Reserve(size_t size) {
    if (n_ + size > buf_.size()) Flush();
  }

  std::ostream& os_;
  std::vector<char> buf_;
  size_t n_ = 0;
};

}  // namespace diamesh

#endif  // DIAMESH_CORE_IO_CHUNK_WRITER_H_

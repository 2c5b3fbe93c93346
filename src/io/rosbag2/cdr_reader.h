// Reading CDR-serialized messages (rosbag2's default serialization), written from the OMG
// DDS-XTypes 1.3 spec, 7.4.1 (XCDR version 1, "plain" CDR):
//   * a 4-byte encapsulation header: bytes 0-1 the representation identifier (0x0000 CDR_BE,
//     0x0001 CDR_LE; parameter lists and XCDR2 are refused), bytes 2-3 options (ignored);
//   * then the body, where each primitive of size n (1, 2, 4, 8) starts at an offset that is a
//     multiple of n counted from the end of the header (the start of the body);
//   * strings: uint32 length including the terminating NUL, then the bytes and the NUL;
//   * sequences: uint32 element count, then the elements (each aligned as its type);
//   * fixed arrays: the elements, no count.
// Every read past the end throws DataError "<where>: ..." instead of reading on.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

#include "core/error.h"

namespace dkvins::io {

class CdrReader {
 public:
  // Reads and checks the encapsulation header; DataError for a short buffer or an unsupported
  // representation.
  CdrReader(const uint8_t* data, size_t size, std::string where) : data_(data), size_(size), where_(std::move(where)) {
    if (size_ < 4) throw DataError(where_ + ": CDR message of " + std::to_string(size_) + " bytes has no encapsulation header");
    if (data_[0] != 0 || data_[1] > 1)
      throw DataError(where_ + ": CDR representation 0x" + Hex(data_[0]) + Hex(data_[1]) +
                      " not supported (plain CDR only: 0x0000 big endian, 0x0001 little endian)");
    little_ = data_[1] == 1;
    pos_ = 4;
  }

  const std::string& where() const { return where_; }
  size_t remaining() const { return size_ - pos_; }

  uint8_t U8() { return Fixed<uint8_t>("uint8"); }
  uint32_t U32() { return Fixed<uint32_t>("uint32"); }
  int32_t I32() { return Fixed<int32_t>("int32"); }
  double F64() { return Fixed<double>("float64"); }
  std::string String(const char* what) {
    const uint32_t n = U32();
    if (n == 0) throw DataError(where_ + ": " + what + ": CDR string of length 0 (the NUL is counted)");
    Need(n, what);
    if (data_[pos_ + n - 1] != 0) throw DataError(where_ + ": " + what + ": CDR string not NUL-terminated");
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n - 1);
    pos_ += n;
    return s;
  }
  // sequence<uint8>: the count, then the bytes, returned as a pointer into the buffer.
  const uint8_t* Bytes(const char* what, uint32_t* count) {
    *count = U32();
    Need(*count, what);
    const uint8_t* p = data_ + pos_;
    pos_ += *count;
    return p;
  }
  void SkipF64(int n, const char* what) {
    for (int i = 0; i < n; ++i) Fixed<double>(what);
  }

 private:
  static std::string Hex(uint8_t b) {
    const char* d = "0123456789abcdef";
    return std::string{d[b >> 4], d[b & 15]};
  }
  void Need(size_t n, const char* what) const {
    if (n > remaining())
      throw DataError(where_ + ": " + what + " needs " + std::to_string(n) + " bytes, only " +
                      std::to_string(remaining()) + " left (truncated or wrong length)");
  }
  template <typename T>
  T Fixed(const char* what) {
    const size_t body = pos_ - 4, pad = (sizeof(T) - body % sizeof(T)) % sizeof(T);
    Need(pad + sizeof(T), what);
    pos_ += pad;
    uint8_t bytes[sizeof(T)];
    std::memcpy(bytes, data_ + pos_, sizeof(T));
    if (!little_)  // the hosts built for are little endian
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
    T v;
    std::memcpy(&v, bytes, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  bool little_ = true;
  std::string where_;
};

}  // namespace dkvins::io

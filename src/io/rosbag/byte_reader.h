// Bounds-checked little-endian reading of a byte range (ROS serialization and bag records are
// little-endian). Every read past the end throws DataError "<where>: ..." instead of reading on.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

#include "core/error.h"

namespace dkvins::io {

class ByteReader {
 public:
  // `where` names the bytes in error messages ("bag.bag: message of /imu0 at 12.5 s").
  ByteReader(const uint8_t* data, size_t size, std::string where) : data_(data), size_(size), where_(std::move(where)) {}

  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }
  const uint8_t* current() const { return data_ + pos_; }
  const std::string& where() const { return where_; }

  uint8_t U8() { return Fixed<uint8_t>("uint8"); }
  uint32_t U32() { return Fixed<uint32_t>("uint32"); }
  uint64_t U64() { return Fixed<uint64_t>("uint64"); }
  double F64() { return Fixed<double>("float64"); }
  // ROS string / uint8[]: uint32 length, then the bytes.
  std::string String(const char* what) {
    const uint32_t n = U32();
    Need(n, what);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  // A uint32 length, then that many bytes, returned as a pointer into the range.
  const uint8_t* Block(const char* what, uint32_t* length) {
    *length = U32();
    Need(*length, what);
    const uint8_t* p = data_ + pos_;
    pos_ += *length;
    return p;
  }
  void Skip(size_t n, const char* what) {
    Need(n, what);
    pos_ += n;
  }
  void Need(size_t n, const char* what) const {
    if (n > remaining())
      throw DataError(where_ + ": " + what + " needs " + std::to_string(n) + " bytes, only " +
                      std::to_string(remaining()) + " left (truncated or wrong length)");
  }

 private:
  template <typename T>
  T Fixed(const char* what) {
    Need(sizeof(T), what);
    T v;
    std::memcpy(&v, data_ + pos_, sizeof(T));  // x86/ARM little-endian hosts, as ROS itself assumes
    pos_ += sizeof(T);
    return v;
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  std::string where_;
};

}  // namespace dkvins::io

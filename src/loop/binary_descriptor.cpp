#include "loop/binary_descriptor.h"

#include <cstring>
#include <string>

#include "core/error.h"

namespace dkvins::loop {

DescriptorSet::DescriptorSet(int bits, std::size_t count) {
  if (bits <= 0 || bits % 64 != 0)
    throw DataError("DescriptorSet: bits must be a positive multiple of 64, got " + std::to_string(bits));
  bits_ = bits;
  words_per_ = bits / 64;
  data_.assign(count * words_per_, 0);
}

DescriptorSet DescriptorSet::FromMat(const cv::Mat& rows, int bits_if_empty) {
  if (rows.empty() || rows.rows == 0) {
    DescriptorSet s;
    if (bits_if_empty > 0) s = DescriptorSet(bits_if_empty);
    return s;
  }
  if (rows.type() != CV_8UC1)
    throw DataError("DescriptorSet::FromMat: expected CV_8UC1 rows of packed bits, got type " +
                    std::to_string(rows.type()));
  const int bits = (rows.cols * 8 + 63) / 64 * 64;
  DescriptorSet s(bits, static_cast<std::size_t>(rows.rows));
  for (int r = 0; r < rows.rows; ++r) {
    const unsigned char* src = rows.ptr<unsigned char>(r);
    std::uint64_t* dst = s[static_cast<std::size_t>(r)];
    // Explicit byte -> word packing (independent of host endianness).
    for (int b = 0; b < rows.cols; ++b) dst[b / 8] |= static_cast<std::uint64_t>(src[b]) << (8 * (b % 8));
  }
  return s;
}

cv::Mat DescriptorSet::ToMat() const {
  cv::Mat m(static_cast<int>(size()), bits_ / 8, CV_8U);
  for (std::size_t r = 0; r < size(); ++r) {
    unsigned char* dst = m.ptr<unsigned char>(static_cast<int>(r));
    const std::uint64_t* src = (*this)[r];
    for (int b = 0; b < bits_ / 8; ++b) dst[b] = static_cast<unsigned char>(src[b / 8] >> (8 * (b % 8)));
  }
  return m;
}

void DescriptorSet::Append(const std::uint64_t* d) { data_.insert(data_.end(), d, d + words_per_); }

void DescriptorSet::Append(const DescriptorSet& other) {
  if (other.bits_ == 0) return;
  if (bits_ == 0) {
    bits_ = other.bits_;
    words_per_ = other.words_per_;
  }
  if (other.bits_ != bits_)
    throw DataError("DescriptorSet::Append: " + std::to_string(other.bits_) + "-bit descriptors into a " +
                    std::to_string(bits_) + "-bit set");
  data_.insert(data_.end(), other.data_.begin(), other.data_.end());
}

void BitwiseMajority(const DescriptorSet& set, const std::vector<std::uint32_t>& indices, std::uint64_t* out) {
  const int words = set.words();
  const int bits = set.bits();
  std::memset(out, 0, sizeof(std::uint64_t) * static_cast<std::size_t>(words));
  if (indices.empty()) return;
  std::vector<std::uint32_t> ones(static_cast<std::size_t>(bits), 0);
  for (std::uint32_t i : indices) {
    const std::uint64_t* d = set[i];
    for (int w = 0; w < words; ++w) {
      std::uint64_t x = d[w];
      while (x) {  // visit set bits only
        const int b = __builtin_ctzll(x);
        ++ones[static_cast<std::size_t>(w * 64 + b)];
        x &= x - 1;
      }
    }
  }
  const std::size_t n = indices.size();
  for (int b = 0; b < bits; ++b)
    if (2 * static_cast<std::size_t>(ones[static_cast<std::size_t>(b)]) > n) out[b / 64] |= 1ull << (b % 64);
}

}  // namespace dkvins::loop

// Binary descriptors for bag-of-words: a fixed number of bits (a multiple of 64) per
// descriptor, stored as uint64 words, compared by Hamming distance (popcount).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace dkvins::loop {

// Hamming distance between two descriptors of `words` uint64 words each.
inline int HammingDistance(const std::uint64_t* a, const std::uint64_t* b, int words) {
  int d = 0;
  for (int w = 0; w < words; ++w) d += __builtin_popcountll(a[w] ^ b[w]);
  return d;
}

// A contiguous set of equally sized binary descriptors (row i = words()[i*words .. ]).
// Bit j of a descriptor is bit (j % 64) of word j / 64; a cv::Mat row of bytes maps byte b to
// bits 8b..8b+7 (LSB first), the packing of ORB and of BinarizeDescriptors.
class DescriptorSet {
 public:
  DescriptorSet() = default;
  // `bits` must be a positive multiple of 64; `count` zero descriptors.
  explicit DescriptorSet(int bits, std::size_t count = 0);

  // CV_8U rows (e.g. ORB: 32 bytes = 256 bits; binarized learned: 16 bytes = 128 bits). The
  // bit count is rounded up to a multiple of 64 with zero padding. Empty -> empty set (bits 0
  // unless `bits_if_empty` is given). Throws DataError for a non-CV_8U or multi-channel Mat.
  static DescriptorSet FromMat(const cv::Mat& rows, int bits_if_empty = 0);
  // CV_8U, one row per descriptor, bits() / 8 bytes per row.
  cv::Mat ToMat() const;

  int bits() const { return bits_; }
  int words() const { return bits_ / 64; }
  std::size_t size() const { return words_per_ == 0 ? 0 : data_.size() / words_per_; }
  bool empty() const { return size() == 0; }

  const std::uint64_t* operator[](std::size_t i) const { return data_.data() + i * words_per_; }
  std::uint64_t* operator[](std::size_t i) { return data_.data() + i * words_per_; }
  bool Bit(std::size_t i, int bit) const { return ((*this)[i][bit / 64] >> (bit % 64)) & 1u; }

  // Appends one descriptor of words() words / all of `other` (same bits; DataError otherwise;
  // an empty set without bits adopts the other's).
  void Append(const std::uint64_t* d);
  void Append(const DescriptorSet& other);
  void Reserve(std::size_t n) { data_.reserve(n * words_per_); }
  void Clear() { data_.clear(); }
  const std::vector<std::uint64_t>& data() const { return data_; }
  std::vector<std::uint64_t>& data() { return data_; }

  int Distance(std::size_t i, std::size_t j) const { return HammingDistance((*this)[i], (*this)[j], words_per_); }

  bool operator==(const DescriptorSet& o) const { return bits_ == o.bits_ && data_ == o.data_; }

 private:
  int bits_ = 0;
  int words_per_ = 0;
  std::vector<std::uint64_t> data_;
};

// Bitwise majority of the selected descriptors of `set` (the k-majority centroid, Grana et al.
// 2013 as used by Galvez-Lopez & Tardos 2012): bit j is 1 iff more than half of them have it
// set (ties -> 0). Writes set.words() words to `out`.
void BitwiseMajority(const DescriptorSet& set, const std::vector<std::uint32_t>& indices, std::uint64_t* out);

}  // namespace dkvins::loop

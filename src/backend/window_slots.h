// The sliding window's frame states, in slots whose addresses never change. Ceres blocks and the
// marginalization prior point into a frame's pose / speed-bias arrays, so dropping a frame moves
// slot pointers: no state is copied and no prior re-pointed (issue 14).
#pragma once
#include <algorithm>
#include <memory>
#include <vector>

namespace dkvins::backend {

template <class T>
class WindowSlots {
 public:
  explicit WindowSlots(int capacity) {
    for (int i = 0; i < capacity; ++i) slots_.push_back(std::make_unique<T>());
  }
  int capacity() const { return static_cast<int>(slots_.size()); }
  T& operator[](int i) { return *slots_[i]; }
  const T& operator[](int i) const { return *slots_[i]; }
  // Takes frame i out of the window order: frames i+1.. move down one index, each keeping its
  // address, and slot i goes to the end, free for reuse (its old value stays until then).
  void Retire(int i) { std::rotate(slots_.begin() + i, slots_.begin() + i + 1, slots_.end()); }

 private:
  std::vector<std::unique_ptr<T>> slots_;
};

}  // namespace dkvins::backend

#include "pipeline/prefetching_frame_source.h"

#include <utility>

namespace dkvins::pipeline {

PrefetchingFrameSource::PrefetchingFrameSource(FrameSource& source, int depth)
    : source_(source), queue_(static_cast<std::size_t>(depth < 1 ? 1 : depth)) {}

PrefetchingFrameSource::~PrefetchingFrameSource() {
  queue_.Close();  // a reader blocked on a full queue returns; one inside source_.Next finishes that frame
  if (reader_.joinable()) reader_.join();
}

void PrefetchingFrameSource::ReadAhead() {
  for (;;) {
    Item item;
    try {
      if (!source_.Next(&item.frame)) break;
    } catch (...) {
      item.error = std::current_exception();
      queue_.Push(std::move(item));
      break;
    }
    if (!queue_.Push(std::move(item))) return;  // closed: the run stopped
  }
  queue_.Close();  // the end: Pop drains what is queued, then returns nothing
}

bool PrefetchingFrameSource::Next(FrameInput* out) {
  if (done_) return false;
  if (!reader_.joinable()) reader_ = std::thread([this] { ReadAhead(); });
  std::optional<Item> item = queue_.Pop();
  if (!item) {
    done_ = true;
    return false;
  }
  if (item->error) {
    done_ = true;
    std::rethrow_exception(item->error);
  }
  *out = std::move(item->frame);
  return true;
}

}  // namespace dkvins::pipeline

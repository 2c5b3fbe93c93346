#include "pipeline/prefetching_frame_source.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <utility>

namespace dkvins::pipeline {
namespace {
constexpr int kReaderNice = 10;
}  // namespace

PrefetchingFrameSource::PrefetchingFrameSource(FrameSource& source, int depth)
    : source_(source), queue_(static_cast<std::size_t>(depth < 1 ? 1 : depth)) {}

PrefetchingFrameSource::~PrefetchingFrameSource() {
  queue_.Close();  // a reader blocked on a full queue returns; one inside source_.Next finishes that frame
  if (reader_.joinable()) reader_.join();
}

void PrefetchingFrameSource::ReadAhead() {
  // Below the tracking and estimator threads (Linux nice values are per thread): on 2 cores the
  // three threads share the CPU, and reading ahead should use what they leave, not lengthen each
  // frame's tracking. Best effort: without permission the thread keeps its priority.
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kReaderNice);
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

// Reads the next frames of a source in a thread of its own, ahead of the tracker. Decoding the
// two PNG images of a frame is a third of the front-end thread's work on EuRoC images
// (callgrind: 53 of ~164 M instructions per frame): in its own thread it overlaps tracking and
// the estimator instead of delaying both. Frames come out in order and unchanged; only when
// they are read changes. Threaded runs use it; deterministic runs read in their one thread.
#pragma once
#include <exception>
#include <thread>

#include "core/bounded_queue.h"
#include "pipeline/frame_source.h"

namespace dkvins::pipeline {

class PrefetchingFrameSource : public FrameSource {
 public:
  // `depth`: frames read ahead (>= 1). Nothing is read before the first Next.
  PrefetchingFrameSource(FrameSource& source, int depth);
  ~PrefetchingFrameSource() override;  // stops reading ahead; waits for a read in progress
  PrefetchingFrameSource(const PrefetchingFrameSource&) = delete;
  PrefetchingFrameSource& operator=(const PrefetchingFrameSource&) = delete;

  // The source's next frame; an error the source threw on a frame is thrown here, in its turn.
  bool Next(FrameInput* out) override;
  int size() const override { return source_.size(); }
  const std::vector<CameraCalibration>& cameras() const override { return source_.cameras(); }
  const ImuNoise& imu_noise() const override { return source_.imu_noise(); }
  bool has_imu() const override { return source_.has_imu(); }

 private:
  struct Item {
    FrameInput frame;
    std::exception_ptr error;  // set: the source threw instead of returning this frame
  };
  void ReadAhead();

  FrameSource& source_;
  BoundedQueue<Item> queue_;
  std::thread reader_;
  bool done_ = false;  // the consumer saw the end or an error
};

}  // namespace dkvins::pipeline

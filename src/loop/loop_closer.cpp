#include "loop/loop_closer.h"
#include "core/elapsed.h"

#include <algorithm>
#include <chrono>

#include "core/error.h"
#include "core/log.h"
#include "loop/vocabulary_io.h"

namespace dkvins::loop {

std::shared_ptr<const Vocabulary> LoadLoopVocabulary(LoopOptions* options) {
  if (!options->enabled) return nullptr;
  std::string path = FindVocabulary(options->vocabulary, options->config_dir);
  if (path.empty() && !options->vocabulary.empty()) {
    // A front-end specific vocabulary that was not built: loop closure still works with the
    // default ORB vocabulary when keyframes are described with ORB (said once, with where it looked).
    const std::string fallback = FindVocabulary("");
    spdlog::warn("loop closure: vocabulary '{}' not found ({}){}", options->vocabulary,
                 VocabularySearchPlaces(options->vocabulary, options->config_dir),
                 fallback.empty() ? "" : "; using the default ORB vocabulary with ORB keyframe descriptors");
    if (fallback.empty()) {
      spdlog::warn("loop closure off: the default vocabulary is missing too (built by `cmake --build build`)");
      return nullptr;
    }
    path = fallback;
    options->vocabulary.clear();
    options->descriptor = "orb";
  }
  if (path.empty()) {
    spdlog::warn("loop closure off: no vocabulary vocab/orb_default.bin next to the executable (built by "
                 "`cmake --build build`, target vocab_default; looked in {})",
                 VocabularySearchPlaces(""));
    return nullptr;
  }
  spdlog::info("loop closure: vocabulary {}", path);
  return std::make_shared<const Vocabulary>(LoadVocabulary(path));
}

namespace {
// loop.descriptor "orb": the KLT path of the describer (ORB at the tracked corners).
frontend::FrontendOptions DescriberFrontend(const frontend::FrontendOptions& frontend, const LoopOptions& options) {
  frontend::FrontendOptions f = frontend;
  if (options.descriptor == "orb") f.tracker = "klt";
  return f;
}
}  // namespace

LoopCloser::LoopCloser(const LoopOptions& options, const CameraCalibration& cam0, const frontend::FrontendOptions& frontend,
                       std::shared_ptr<const Vocabulary> vocabulary, bool deterministic)
    : options_(options),
      cam_(cam0),
      voc_(std::move(vocabulary)),
      describer_(DescriberFrontend(frontend, options), options.describer),
      detector_(options.detector, cam0),
      graph_([&] {
        PoseGraphOptions o;
        o.mode = options.mode;
        return o;
      }()),
      deterministic_(deterministic || !options.threaded) {
  if (!voc_ || voc_->empty()) throw ConfigError("loop closure needs a vocabulary");
  segments_.resize(1);  // index 0: the loaded map (segment -1)
  if (!deterministic_) {
    queue_ = std::make_unique<BoundedQueue<Job>>(512);
    worker_ = std::thread([this] {
      while (auto job = queue_->Pop()) {
        try {
          Process(job->kd, job->image, job->now, job->features.get());
        } catch (const std::exception& e) {
          spdlog::error("loop closure: keyframe {} failed: {}", job->kd.t, e.what());
        }
      }
    });
  }
}

LoopCloser::~LoopCloser() { Finish(); }

void LoopCloser::Finish() {
  if (finished_) return;
  finished_ = true;
  if (queue_) {
    queue_->Close();
    if (worker_.joinable()) worker_.join();
  }
}

int LoopCloser::AbandonQueued() {
  const int dropped = queue_ && !finished_ ? static_cast<int>(queue_->Clear()) : 0;
  Finish();
  return dropped;
}

void LoopCloser::AddKeyframe(const KeyframeData& kd, const cv::Mat& image, Timestamp now,
                             std::shared_ptr<const frontend::ExtractedFeatures> features) {
  if (!options_.describer.reuse_frontend_features) features.reset();
  if (deterministic_) {
    Process(kd, image, now, features.get());
    return;
  }
  queue_->Push(Job{kd, image, now, std::move(features)});
}

void LoopCloser::LoadMap(const MapData& map) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!keyframes_.empty()) throw DataError("map: must be loaded before the first keyframe");
  if (map.poses.size() != map.keyframes.size()) throw DataError("map: pose and keyframe counts differ");
  for (size_t i = 0; i < map.keyframes.size(); ++i) {
    LoopKeyframe kf = map.keyframes[i];
    kf.id = static_cast<int>(i);
    kf.segment = -1;
    if (kf.descriptors.bits() != 0 && kf.descriptors.bits() != voc_->descriptor_bits())
      throw DataError("map: descriptors have " + std::to_string(kf.descriptors.bits()) +
                      " bits, the vocabulary " + std::to_string(voc_->descriptor_bits()));
    if (kf.bow.empty()) voc_->Transform(kf.descriptors, &kf.bow, &kf.fv, options_.detector.fv_levels_up);
    const int node = graph_.AddNode(kf.t, kf.T_W_B_odom, map.poses[i], false);
    graph_.SetFixed(node);
    // Keyframes saved undescribed (loop.describe_interval_s) are pose-graph nodes only, as in the
    // run that made the map: in the database they would break its neighbourhoods (the island).
    if (!kf.bow.empty()) db_.Add(kf.id, kf.bow, kf.fv);
    keyframes_.push_back(std::move(kf));
  }
  for (const auto& e : map.edges) {
    if (e.i < 0 || e.j < 0 || e.i >= graph_.size() || e.j >= graph_.size())
      throw DataError("map: edge between unknown keyframes " + std::to_string(e.i) + ", " + std::to_string(e.j));
    graph_.AddEdge(e);
  }
  segments_[0].linked = true;
  stats_.map_keyframes = static_cast<int>(map.keyframes.size());
}

LoopKeyframe LoopCloser::BareKeyframe(const KeyframeData& kd) const {
  LoopKeyframe kf;
  kf.t = kd.t;
  kf.segment = kd.segment;
  kf.T_W_B_odom = kd.T_W_B;
  kf.descriptors = DescriptorSet(voc_->descriptor_bits());
  return kf;
}

LoopKeyframe LoopCloser::DescribeKeyframe(const KeyframeData& kd, const cv::Mat& image,
                                          const frontend::ExtractedFeatures* features, bool* from_frontend) const {
  LoopKeyframe kf = BareKeyframe(kd);
  std::vector<TrackedFeature> tracked;
  for (const auto& f : kd.features) {
    TrackedFeature tf;
    tf.id = f.id;
    tf.uv0 = f.uv0;
    tf.xy0 = f.xy0;
    tracked.push_back(tf);
  }
  KeyframeDescriptors desc;
  if (!image.empty()) {
    try {
      desc = describer_.Describe(image, tracked, features);
      *from_frontend = features != nullptr && describer_.uses_extractor();
    } catch (const DataError& e) {
      spdlog::warn("loop closure: keyframe {} not described: {}", kd.t, e.what());
    }
  }
  const SE3 T_B_W = kd.T_W_B.Inverse();
  for (size_t k = 0; k < desc.size(); ++k) {
    const Vec2 uv(desc.keypoints[k].pt.x, desc.keypoints[k].pt.y);
    Vec2 xy;
    bool has_point = false;
    Vec3 p_B = Vec3::Zero();
    const int ti = desc.tracked_index[k];
    if (ti >= 0) {
      const auto& f = kd.features[ti];
      xy = f.xy0;
      if (f.has_point) {
        p_B = T_B_W * f.p_W;
        has_point = p_B.allFinite();
      }
    } else if (!cam_.camera.UndistortToNormalized(uv, &xy)) {
      continue;
    }
    if (desc.descriptors.bits() != voc_->descriptor_bits()) break;
    kf.uv.push_back(uv);
    kf.xy.push_back(xy);
    kf.has_point.push_back(has_point);
    kf.p_B.push_back(p_B);
    kf.descriptors.Append(desc.descriptors[k]);
  }
  voc_->Transform(kf.descriptors, &kf.bow, &kf.fv, options_.detector.fv_levels_up);
  return kf;
}

bool LoopCloser::ShouldDescribe(const KeyframeData& kd) {
  const bool due = kd.segment != last_segment_ || !segment_described_ ||
                   kd.t - last_described_t_ >= static_cast<Timestamp>(options_.describe_interval_s * 1e9);
  if (!due) return false;
  last_described_t_ = kd.t;
  segment_described_ = true;
  return true;
}

void LoopCloser::Process(const KeyframeData& kd, const cv::Mat& image, Timestamp now,
                         const frontend::ExtractedFeatures* features) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool describe = ShouldDescribe(kd);
  bool from_frontend = false;
  LoopKeyframe kf = describe ? DescribeKeyframe(kd, image, features, &from_frontend) : BareKeyframe(kd);
  const double describe_ms = MsSince(t0);

  int node = 0;
  EntryId max_candidate = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (describe) stats_.describe_ms.push_back(describe_ms);
    stats_.undescribed += !describe;
    ++stats_.keyframes;
    stats_.described_from_frontend += from_frontend;
    const size_t si = SegmentIndex(kf.segment);
    if (segments_.size() <= si) segments_.resize(si + 1);
    bool any_linked = false;
    for (const auto& s : segments_) any_linked = any_linked || s.linked;
    // Initial estimate: the odometry moved by the latest correction (continuity across resets).
    SE3 C;
    if (!run_nodes_.empty()) {
      const int last = run_nodes_.back();
      C = graph_.pose(last) * graph_.odometry(last).Inverse();
    }
    const bool new_segment = kf.segment != last_segment_;
    node = graph_.AddNode(kf.t, kf.T_W_B_odom, C * kf.T_W_B_odom, !new_segment);
    if (new_segment) {
      segments_[si].first_node = node;
      if (!any_linked) segments_[si].linked = true;  // the first segment defines the map frame
      graph_.SetFixed(node);                         // gauge (first segment) or placeholder until linked
    }
    last_segment_ = kf.segment;
    kf.id = node;
    run_nodes_.push_back(node);
    // Candidates: not among the last exclude_recent keyframes nor the last exclude_recent_s seconds.
    max_candidate = node - options_.detector.exclude_recent;
    const Timestamp t_min = kf.t - static_cast<Timestamp>(options_.exclude_recent_s * 1e9);
    for (int r = static_cast<int>(run_nodes_.size()) - 1; r >= 0 && graph_.time(run_nodes_[r]) >= t_min; --r)
      max_candidate = std::min<EntryId>(max_candidate, run_nodes_[r]);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);  // readers look up segments of keyframes_
    keyframes_.push_back(kf);
  }
  if (!describe) return;  // a pose-graph node only: neither queried nor in the database
  const auto match = detector_.Process(keyframes_.back(), keyframes_, &db_, max_candidate);

  std::lock_guard<std::mutex> lock(mutex_);
  const auto& ds = detector_.stats();
  stats_.queries = ds.queries;
  stats_.candidates = ds.candidates;
  stats_.verified = ds.verified;
  stats_.rejected = ds.rejected;
  stats_.query_ms = ds.query_ms;
  stats_.verify_ms = ds.verify_ms;
  stats_.rejection_reasons = ds.rejection_reasons;
  if (!match) return;
  const int c = match->candidate, q = match->query;
  const int seg_c = keyframes_[c].segment, seg_q = kf.segment;
  if (!segments_[SegmentIndex(seg_c)].linked && seg_c != seg_q) return;  // both sides float: no use yet
  if (!segments_[SegmentIndex(seg_q)].linked) {
    LinkSegment(seg_q, q, graph_.pose(c) * match->T_candidate_query);
    ++stats_.relocalizations;
    if (seg_c == -1 && !first_map_link_) first_map_link_ = std::max(now, kf.t);
    spdlog::info("loop closure: segment {} relocalized at keyframe {} (t={}) against {}", seg_q, q, kf.t, c);
  }
  graph_.AddLoopEdge(c, q, match->T_candidate_query);
  ++stats_.loops_applied;
  stats_.loops.push_back(*match);
  if (++loops_since_opt_ >= options_.optimize_every) {
    loops_since_opt_ = 0;
    const auto p0 = std::chrono::steady_clock::now();
    graph_.Optimize();
    stats_.pose_graph_ms.push_back(MsSince(p0));
  }
}

void LoopCloser::LinkSegment(int segment, int query_node, const SE3& desired) {
  // Offset that moves the query keyframe onto its loop-measured pose; 4-DoF: yaw + translation.
  const SE3 cur = graph_.pose(query_node);
  SE3 off = desired * cur.Inverse();
  if (options_.mode == PoseGraphMode::k4Dof) {
    const Mat3 R = RotZ(YawOf(off.R()));
    off = SE3(R, Vec3(desired.t() - R * cur.t()));
  }
  for (int n : run_nodes_)
    if (keyframes_[n].segment == segment) graph_.SetPose(n, off * graph_.pose(n));
  Segment& s = segments_[SegmentIndex(segment)];
  s.linked = true;
  // The map (a loaded map or the first segment) holds the gauge; this one now hangs on its loops.
  if (s.first_node >= 0) graph_.SetFixed(s.first_node, false);
}

std::optional<SE3> LoopCloser::Correct(Timestamp t, const SE3& odom) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (run_nodes_.empty()) return std::nullopt;
  auto it = std::upper_bound(run_nodes_.begin(), run_nodes_.end(), t,
                             [&](Timestamp v, int n) { return v < graph_.time(n); });
  const int n = it == run_nodes_.begin() ? run_nodes_.front() : *(it - 1);
  if (!segments_[SegmentIndex(keyframes_[n].segment)].linked) return std::nullopt;
  return graph_.pose(n) * graph_.odometry(n).Inverse() * odom;
}

Trajectory LoopCloser::CorrectTrajectory(const Trajectory& odometry) const {
  Trajectory out;
  for (const auto& p : odometry)
    if (auto c = Correct(p.t, p.T_W_B)) out.push_back({p.t, *c});
  return out;
}

Trajectory LoopCloser::CorrectedKeyframes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return CorrectedKeyframesLocked();
}

Trajectory LoopCloser::CorrectedKeyframesLocked() const {
  Trajectory out;
  for (int n : run_nodes_)
    if (segments_[SegmentIndex(keyframes_[n].segment)].linked) out.push_back({graph_.time(n), graph_.pose(n)});
  return out;
}

MapData LoopCloser::ExportMap() const {
  std::lock_guard<std::mutex> lock(mutex_);
  MapData m;
  m.descriptor_bits = voc_->descriptor_bits();
  for (const auto& kf : keyframes_) {
    if (!segments_[SegmentIndex(kf.segment)].linked) continue;  // not in the map frame
    m.keyframes.push_back(kf);
    m.poses.push_back(graph_.pose(kf.id));
  }
  // Renumber: keyframes of unlinked segments were left out.
  std::vector<int> new_id(keyframes_.size(), -1);
  for (size_t i = 0; i < m.keyframes.size(); ++i) {
    new_id[m.keyframes[i].id] = static_cast<int>(i);
    m.keyframes[i].id = static_cast<int>(i);
  }
  for (auto e : graph_.edges()) {
    if (new_id[e.i] < 0 || new_id[e.j] < 0) continue;
    e.i = new_id[e.i];
    e.j = new_id[e.j];
    m.edges.push_back(e);
  }
  return m;
}

bool LoopCloser::TryPeek(std::vector<LoopMatch>* loops, Trajectory* corrected_keyframes) const {
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return false;
  *loops = stats_.loops;
  *corrected_keyframes = CorrectedKeyframesLocked();
  return true;
}

LoopStats LoopCloser::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::optional<Timestamp> LoopCloser::first_map_link() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_map_link_;
}

}  // namespace dkvins::loop

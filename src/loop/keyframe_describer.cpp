#include "loop/keyframe_describer.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>
#include <opencv2/features2d.hpp>

#include "core/error.h"

namespace dkvins::loop {
namespace {

constexpr int kOrbPatch = 31;  // cv::ORB default patch size
// ORB::compute drops keypoints closer than this to the image border. Without rotation the
// BRIEF pairs stay within patch/2 = 15 px of the keypoint (plus the smoothing kernel), so 19 px
// keeps corners that the default edge threshold (31) would throw away.
constexpr int kOrbBorder = 19;

// The front-end's own features: it knows which output track each keypoint became.
void AssociateByTrackId(const std::vector<FeatureId>& track_ids, const std::vector<TrackedFeature>& tracked,
                        std::vector<cv::KeyPoint>* keypoints) {
  std::unordered_map<FeatureId, int> index_of;
  for (std::size_t t = 0; t < tracked.size(); ++t) index_of.emplace(tracked[t].id, static_cast<int>(t));
  for (std::size_t k = 0; k < keypoints->size(); ++k) {
    const auto it = track_ids[k] != 0 ? index_of.find(track_ids[k]) : index_of.end();
    (*keypoints)[k].class_id = it != index_of.end() ? it->second : -1;
  }
}

// Keypoints extracted here (no front-end features for this image): each tracked feature takes the
// nearest keypoint within the radius, the closest pairs first, each keypoint once.
void AssociateByRadius(const std::vector<TrackedFeature>& tracked, double radius_px, std::vector<cv::KeyPoint>* keypoints) {
  const double r2 = radius_px * radius_px;
  struct Pair {
    double d2;
    int t, k;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < tracked.size(); ++t)
    for (std::size_t k = 0; k < keypoints->size(); ++k) {
      const double dx = (*keypoints)[k].pt.x - tracked[t].uv0.x(), dy = (*keypoints)[k].pt.y - tracked[t].uv0.y();
      const double d2 = dx * dx + dy * dy;
      if (d2 <= r2) pairs.push_back({d2, static_cast<int>(t), static_cast<int>(k)});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.d2 < b.d2 || (a.d2 == b.d2 && (a.t < b.t || (a.t == b.t && a.k < b.k)));
  });
  for (cv::KeyPoint& k : *keypoints) k.class_id = -1;
  std::vector<bool> tracked_used(tracked.size(), false);
  for (const Pair& p : pairs) {
    cv::KeyPoint& k = (*keypoints)[static_cast<std::size_t>(p.k)];
    if (tracked_used[static_cast<std::size_t>(p.t)] || k.class_id >= 0) continue;
    tracked_used[static_cast<std::size_t>(p.t)] = true;
    k.class_id = p.t;
  }
}

}  // namespace

int KeyframeDescriptors::NumTracked() const {
  return static_cast<int>(std::count_if(tracked_index.begin(), tracked_index.end(), [](int i) { return i >= 0; }));
}

KeyframeDescriber::KeyframeDescriber(const frontend::FrontendOptions& frontend, const KeyframeDescriberOptions& options)
    : options_(options) {
  if (const std::string e = options_.Check(); !e.empty()) throw ConfigError("keyframe describer: " + e);
  if (frontend.tracker != "klt") extractor_ = frontend::MakeFeatureExtractor(frontend);
}

KeyframeDescriber::KeyframeDescriber(std::unique_ptr<frontend::FeatureExtractor> extractor, const KeyframeDescriberOptions& options)
    : options_(options), extractor_(std::move(extractor)) {
  if (const std::string e = options_.Check(); !e.empty()) throw ConfigError("keyframe describer: " + e);
  if (!extractor_) throw ConfigError("keyframe describer: null feature extractor");
}

KeyframeDescriber::~KeyframeDescriber() = default;

std::string KeyframeDescriber::name() const { return extractor_ ? extractor_->name() : "orb"; }

int KeyframeDescriber::descriptor_bits_hint() const { return extractor_ ? 0 : 256; }

KeyframeDescriptors KeyframeDescriber::Describe(const cv::Mat& gray, const std::vector<TrackedFeature>& tracked,
                                                const frontend::ExtractedFeatures* features) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw DataError(fmt::format("keyframe describer: expected a non-empty 8-bit grey image, got {}x{} type {}", gray.cols,
                                gray.rows, gray.type()));
  KeyframeDescriptors out;
  if (!extractor_) {
    // KLT: ORB (BRIEF pattern, angle 0) at the tracked corners first, then the strongest FAST
    // corners. class_id carries the index into `tracked` (-1 for FAST) through ORB::compute,
    // which drops keypoints whose patch leaves the image.
    std::vector<cv::KeyPoint> kps;
    kps.reserve(tracked.size() + static_cast<std::size_t>(options_.extra_fast_corners));
    for (std::size_t i = 0; i < tracked.size(); ++i) {
      const Vec2& uv = tracked[i].uv0;
      if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) continue;
      kps.emplace_back(cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), kOrbPatch, 0.f, 0.f, 0,
                       static_cast<int>(i));
    }
    if (options_.extra_fast_corners > 0) {
      std::vector<cv::KeyPoint> fast;
      cv::FAST(gray, fast, options_.fast_threshold, true);
      // Inside the ORB border, strongest first (stable order for equal responses).
      const float b = static_cast<float>(kOrbBorder);
      fast.erase(std::remove_if(fast.begin(), fast.end(),
                                [&](const cv::KeyPoint& k) {
                                  return k.pt.x < b || k.pt.y < b || k.pt.x >= gray.cols - b || k.pt.y >= gray.rows - b;
                                }),
                 fast.end());
      std::stable_sort(fast.begin(), fast.end(),
                       [](const cv::KeyPoint& a, const cv::KeyPoint& c) { return a.response > c.response; });
      if (fast.size() > static_cast<std::size_t>(options_.extra_fast_corners))
        fast.resize(static_cast<std::size_t>(options_.extra_fast_corners));
      for (cv::KeyPoint k : fast) {
        k.size = kOrbPatch;
        k.angle = 0.f;
        k.octave = 0;
        k.class_id = -1;
        kps.push_back(k);
      }
    }
    if (kps.empty()) {
      out.descriptors = DescriptorSet(256);
      return out;
    }
    cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(kps.size()), 1.2f, 1, kOrbBorder, 0, 2,
                                           cv::ORB::HARRIS_SCORE, kOrbPatch);
    cv::Mat desc;
    orb->compute(gray, kps, desc);
    out.descriptors = DescriptorSet::FromMat(desc, 256);
    out.keypoints = std::move(kps);
  } else {
    frontend::ExtractedFeatures f = features != nullptr ? *features : extractor_->Extract(gray, options_.max_extracted_features);
    if (features != nullptr && f.image_size != gray.size())
      throw DataError(fmt::format("keyframe describer: front-end features are of a {}x{} image, the keyframe is {}x{}",
                                  f.image_size.width, f.image_size.height, gray.cols, gray.rows));
    cv::Mat bin = f.type == frontend::DescriptorType::kFloat ? frontend::BinarizeDescriptors(f.descriptors) : f.descriptors;
    out.descriptors = DescriptorSet::FromMat(bin);
    out.keypoints = std::move(f.keypoints);
    if (out.descriptors.size() != out.keypoints.size())
      throw DataError(fmt::format("keyframe describer: extractor '{}' gave {} keypoints but {} descriptors",
                                  extractor_->name(), out.keypoints.size(), out.descriptors.size()));
    if (features != nullptr && features->track_ids.size() == out.keypoints.size())
      AssociateByTrackId(features->track_ids, tracked, &out.keypoints);
    else
      AssociateByRadius(tracked, options_.associate_radius_px, &out.keypoints);
  }
  out.tracked_index.resize(out.keypoints.size());
  out.feature_ids.assign(out.keypoints.size(), 0);
  for (std::size_t i = 0; i < out.keypoints.size(); ++i) {
    const int t = out.keypoints[i].class_id;
    out.tracked_index[i] = t;
    if (t >= 0) out.feature_ids[i] = tracked[static_cast<std::size_t>(t)].id;
  }
  return out;
}

}  // namespace dkvins::loop

// MatchingTracker: detect + describe every frame, match to the previous frame, keep ids.
//
// Per frame: (1) preprocess and extract match_candidates keypoints on the left image; (2) match
// the previous frame's keypoints (tracked ones and untracked candidates) to them, candidates
// gated to match_radius_px around the position predicted by the gyro rotation hint; (3) reject
// temporal outliers by RANSAC (temporal_ransac.h); (4) choose at most max_features tracks, min_distance
// apart: continued tracks (longest first), then repeatable candidates (matched to an untracked
// keypoint), then the strongest unmatched keypoints; (5) stereo: match the chosen left features
// to right keypoints inside a band around the calibrated epipolar line, keep those within
// epipolar_threshold_px (MVG eq. 9.12) that triangulate in front of both cameras. With
// refine_lk, continued tracks and right observations are refined by Lucas-Kanade (Bouguet's
// pyramidal LK, cv::calcOpticalFlowPyrLK) started at the matched keypoint.
//
// With describe_interval > 1 (or describe_below_tracked > 0) steps (1)-(5) run on descriptor
// frames only; in between, LK (lk_flow.h) follows the output tracks, then RANSAC, and their right
// observations from the left image, started at the previous disparity; no track starts there. A
// track keeps its last descriptor frame's descriptor for the next descriptor frame's matching.
// LK follows images equalised by follow_equalization (the extractor's own by default).
// learned.stereo_matching lk / seeded: step (5) by that stereo LK too (seeded: from the match).
#include "frontend/matching_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <opencv2/video/tracking.hpp>

#include "core/elapsed.h"
#include "core/error.h"
#include "frontend/epipolar.h"
#include "frontend/image_preprocess.h"
#include "frontend/lk_flow.h"
#include "frontend/ray_angle_mask.h"
#include "frontend/spacing_grid.h"
#include "frontend/temporal_ransac.h"

namespace dkvins::frontend {
namespace {

// Keypoints of one image with their normalized coordinates and track state.
struct FrameState {
  ExtractedFeatures feats;
  std::vector<Vec2> xy;        // undistorted normalized coordinates
  std::vector<char> valid;     // undistortion succeeded and inside the border
  std::vector<FeatureId> id;   // 0 = not an output track in this frame
  std::vector<int> length;     // track length when id != 0
  std::vector<Vec2> uv1;       // right observation of an output track (when has_right)
  std::vector<char> has_right;
};

// The output feature of keypoint j of s (left observation only).
TrackedFeature OutputFeature(const FrameState& s, int j) {
  TrackedFeature f;
  f.id = s.id[j];
  f.uv0 = ToVec(s.feats.keypoints[j].pt);
  f.xy0 = s.xy[j];
  f.track_length = s.length[j];
  return f;
}

}  // namespace

struct MatchingTracker::Impl {
  FrontendOptions opt;
  Camera cam0;
  bool stereo = false;
  StereoPair pair;  // stereo: the right camera
  RayToNormalized to_normalized{90.0};  // set from opt.max_ray_angle_deg
  std::unique_ptr<FeatureExtractor> extractor;
  std::unique_ptr<DescriptorMatcher> temporal, stereo_matcher;
  ImagePreprocessor pre, follow_pre;  // the extractor's images, the LK-followed ones
  bool follow_own = false;            // follow_pre differs from pre
  cv::Mat mask0, mask1;
  FrameState prev;
  bool have_prev = false;
  FeatureId next_id = 1;
  std::optional<Mat3> predicted_R;
  std::string who;
  cv::Mat prev_img;  // preprocessed left image of `prev` (for refine_lk)
  std::vector<cv::Mat> prev_pyr;  // LK pyramid of its follow_pre image (LK following only)
  bool follow = false;            // describe_interval > 1 or describe_below_tracked > 0
  int frames_since_described = 0;
  int tracks_when_described = 0;  // output tracks of the last descriptor frame
  bool last_described = false;    // the last frame ran the extractor (LastLeftFeatures valid)

  Impl(const FrontendOptions& o, const CameraCalibration& c0)
      : opt(o), cam0(c0.camera), pre(o), follow_pre(o, o.EffectiveFollowEqualization()),
        follow_own(o.EffectiveFollowEqualization() != o.EffectiveEqualization()) {}

  bool Inside(const cv::Point2f& p, const Camera& cam) const { return InsideBorder(p, cam, opt.border_px); }

  // Lucas-Kanade refinement: for each k, where the patch of `from` around a[k] lies in `to`,
  // starting at b[k]. refined[k] is empty when LK failed, left the image or moved the point
  // farther than refine_max_px from b[k].
  std::vector<std::optional<cv::Point2f>> Refine(const cv::Mat& from, const cv::Mat& to, const std::vector<cv::Point2f>& a,
                                                 const std::vector<cv::Point2f>& b, const Camera& cam_to) const {
    std::vector<std::optional<cv::Point2f>> refined(a.size());
    if (a.empty()) return refined;
    std::vector<cv::Point2f> out = b;
    std::vector<uchar> status;
    std::vector<float> err;
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.klt_max_iterations, opt.klt_epsilon);
    cv::calcOpticalFlowPyrLK(from, to, a, out, status, err, cv::Size(opt.refine_window, opt.refine_window), 1, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    const double max2 = opt.refine_max_px * opt.refine_max_px;
    for (size_t k = 0; k < a.size(); ++k) {
      const double dx = out[k].x - b[k].x, dy = out[k].y - b[k].y;
      if (status[k] && dx * dx + dy * dy <= max2 && Inside(out[k], cam_to)) refined[k] = out[k];
    }
    return refined;
  }

  // refine_lk for the continued tracks among `chosen`: moves cur's keypoints (and xy).
  void RefineTemporal(const cv::Mat& img, const std::vector<int>& from_prev, const std::vector<int>& chosen,
                      FrameState* cur) const {
    std::vector<int> js;
    std::vector<cv::Point2f> a, b;
    for (int j : chosen) {
      if (cur->length[j] < 2) continue;
      js.push_back(j);
      a.push_back(prev.feats.keypoints[from_prev[j]].pt);
      b.push_back(cur->feats.keypoints[j].pt);
    }
    const auto refined = Refine(prev_img, img, a, b, cam0);
    for (size_t k = 0; k < js.size(); ++k) {
      Vec2 xy;
      if (!refined[k] || !to_normalized(cam0, ToVec(*refined[k]), &xy)) continue;
      cur->feats.keypoints[js[k]].pt = *refined[k];
      cur->xy[js[k]] = xy;
    }
  }

  void Describe(const Camera& cam, FrameState* s) const {
    const int n = s->feats.size();
    s->xy.assign(n, Vec2::Zero());
    s->valid.assign(n, 0);
    s->id.assign(n, 0);
    s->length.assign(n, 0);
    s->uv1.assign(n, Vec2::Zero());
    s->has_right.assign(n, 0);
    for (int i = 0; i < n; ++i) {
      const cv::Point2f& p = s->feats.keypoints[i].pt;
      s->valid[i] = Inside(p, cam) && to_normalized(cam, ToVec(p), &s->xy[i]);
    }
  }

  // allowed(i, j) = 1 when current keypoint j lies within match_radius_px of where previous
  // keypoint i is predicted (rotation hint, else its old position). Empty when not gated.
  cv::Mat TemporalGate(const FrameState& cur) const {
    if (opt.match_radius_px <= 0.0) return cv::Mat();
    const int np = prev.feats.size(), nc = cur.feats.size();
    cv::Mat allowed(np, nc, CV_8UC1, cv::Scalar(0));
    const double r = opt.match_radius_px, r2 = r * r;
    // Bucket current keypoints in cells of size r: only 3x3 neighbouring cells can hold candidates.
    const int gx = static_cast<int>(std::ceil(cam0.width() / r)) + 1, gy = static_cast<int>(std::ceil(cam0.height() / r)) + 1;
    std::vector<std::vector<int>> cells(static_cast<size_t>(gx) * gy);
    auto cell_of = [&](double v, int g) { return std::clamp(static_cast<int>(std::floor(v / r)), 0, g - 1); };
    for (int j = 0; j < nc; ++j) {
      if (!cur.valid[j]) continue;
      const cv::Point2f& p = cur.feats.keypoints[j].pt;
      cells[static_cast<size_t>(cell_of(p.y, gy)) * gx + cell_of(p.x, gx)].push_back(j);
    }
    for (int i = 0; i < np; ++i) {
      if (!prev.valid[i]) continue;
      Vec2 pred = ToVec(prev.feats.keypoints[i].pt);
      if (predicted_R) {
        const Vec3 ray = *predicted_R * Vec3(prev.xy[i].x(), prev.xy[i].y(), 1.0);
        Vec2 uv;
        if (cam0.Project(ray, &uv)) pred = uv;  // fisheye: also past 90 deg
      }
      // Far outside the image (or not finite): no candidate, and no int overflow below.
      if (!(std::abs(pred.x()) < 1e6 && std::abs(pred.y()) < 1e6)) continue;
      const int cx = static_cast<int>(std::floor(pred.x() / r)), cy = static_cast<int>(std::floor(pred.y() / r));
      uchar* row = allowed.ptr<uchar>(i);
      for (int y = cy - 1; y <= cy + 1; ++y) {
        if (y < 0 || y >= gy) continue;
        for (int x = cx - 1; x <= cx + 1; ++x) {
          if (x < 0 || x >= gx) continue;
          for (int j : cells[static_cast<size_t>(y) * gx + x]) {
            const cv::Point2f& p = cur.feats.keypoints[j].pt;
            const double dx = p.x - pred.x(), dy = p.y - pred.y();
            if (dx * dx + dy * dy <= r2) row[j] = 1;
          }
        }
      }
    }
    return allowed;
  }

  // Temporal RANSAC (temporal_ransac.h) on the pairs (prev i, cur j): their inlier flags.
  std::vector<char> Ransac(const std::vector<cv::DMatch>& pairs, const FrameState& cur) const {
    std::vector<Vec2> x0, x1;
    for (const cv::DMatch& m : pairs) {
      x0.push_back(prev.xy[m.queryIdx]);
      x1.push_back(cur.xy[m.trainIdx]);
    }
    return FundamentalInliers(x0, x1, cv::Size(cam0.width(), cam0.height()), opt);
  }

  // Chooses the output tracks among cur's keypoints; fills cur->id / length. Returns the indices
  // chosen, in output order, and counts the new ones.
  std::vector<int> Select(const std::vector<int>& from_prev, FrameState* cur, int* num_new) {
    const int n = cur->feats.size();
    struct Cand {
      int j, cls, length;
      float response;
    };
    std::vector<Cand> cands;
    cands.reserve(n);
    for (int j = 0; j < n; ++j) {
      if (!cur->valid[j]) continue;
      const int i = from_prev[j];
      int cls = 2, length = 0;
      if (i >= 0 && prev.id[i] != 0) {
        cls = 0;
        length = prev.length[i];
      } else if (i >= 0) {
        cls = 1;
      }
      cands.push_back({j, cls, length, cur->feats.keypoints[j].response});
    }
    std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
      if (a.cls != b.cls) return a.cls < b.cls;
      if (a.length != b.length) return a.length > b.length;
      if (a.response != b.response) return a.response > b.response;
      return a.j < b.j;
    });
    SpacingGrid grid(opt.min_distance);
    std::vector<int> chosen;
    for (const Cand& c : cands) {
      if (static_cast<int>(chosen.size()) >= opt.max_features) break;
      const cv::Point2f& p = cur->feats.keypoints[c.j].pt;
      if (!grid.Free(p)) continue;
      grid.Add(p);
      chosen.push_back(c.j);
      if (c.cls == 0) {
        cur->id[c.j] = prev.id[from_prev[c.j]];
        cur->length[c.j] = c.length + 1;
      } else {
        cur->id[c.j] = next_id++;
        cur->length[c.j] = 1;
        ++*num_new;
      }
    }
    return chosen;
  }

  // The stereo pair (x0 in cam0, x1 in cam1) triangulates in front of both cameras.
  bool InFrontOfBoth(const Vec2& x0, const Vec2& x1) const {
    double d0 = 0, d1 = 0;
    return TriangulateDepths(x0, x1, pair.R_10, pair.t_10, &d0, &d1) && d0 > 0.0 && d1 > 0.0;
  }

  // Right observations for out->features (left keypoints `chosen` of cur); returns the number
  // of descriptor matches rejected by the epipolar / depth check.
  int MatchStereo(const cv::Mat& left_img, const cv::Mat& right_img, const FrameState& cur, const std::vector<int>& chosen,
                  FeatureFrame* out) {
    FrameState r;
    const auto t_extract = std::chrono::steady_clock::now();
    r.feats = extractor->Extract(right_img, opt.match_candidates, mask1);
    out->timing.extract_ms += MsSince(t_extract);
    Describe(pair.cam1, &r);
    const int nl = static_cast<int>(chosen.size()), nr = r.feats.size();
    if (nl == 0 || nr == 0) return 0;
    ExtractedFeatures left;
    left.type = cur.feats.type;
    left.image_size = cur.feats.image_size;
    left.keypoints.reserve(nl);
    left.descriptors.create(nl, cur.feats.descriptors.cols, cur.feats.descriptors.type());
    for (int s = 0; s < nl; ++s) {
      left.keypoints.push_back(cur.feats.keypoints[chosen[s]]);
      cur.feats.descriptors.row(chosen[s]).copyTo(left.descriptors.row(s));
    }
    auto depth_ok = [&](const Vec2& x0, const Vec2& x1) { return InFrontOfBoth(x0, x1); };
    cv::Mat allowed(nl, nr, CV_8UC1, cv::Scalar(0));
    for (int s = 0; s < nl; ++s) {
      const Vec2& x0 = cur.xy[chosen[s]];
      uchar* row = allowed.ptr<uchar>(s);
      for (int k = 0; k < nr; ++k)
        if (r.valid[k] && pair.EpipolarDistancePx(x0, r.xy[k]) < opt.stereo_band_px &&
            depth_ok(x0, r.xy[k]))
          row[k] = 1;
    }
    std::vector<cv::DMatch> matches;
    const auto t_match = std::chrono::steady_clock::now();
    for (const cv::DMatch& m : stereo_matcher->Match(left, r.feats, allowed))
      if (m.queryIdx >= 0 && m.queryIdx < nl && m.trainIdx >= 0 && m.trainIdx < nr) matches.push_back(m);
    out->timing.match_ms += MsSince(t_match);
    // Right positions: the matched keypoints, or their LK refinement.
    std::vector<cv::Point2f> uv1(matches.size());
    std::vector<Vec2> x1(matches.size());
    std::vector<char> ok(matches.size());
    for (size_t k = 0; k < matches.size(); ++k) {
      uv1[k] = r.feats.keypoints[matches[k].trainIdx].pt;
      x1[k] = r.xy[matches[k].trainIdx];
      ok[k] = r.valid[matches[k].trainIdx];
    }
    if (opt.refine_lk) {
      std::vector<cv::Point2f> a;
      for (const cv::DMatch& m : matches) a.push_back(cur.feats.keypoints[chosen[m.queryIdx]].pt);
      const auto refined = Refine(left_img, right_img, a, uv1, pair.cam1);
      for (size_t k = 0; k < matches.size(); ++k) {
        Vec2 xy;
        if (!refined[k] || !to_normalized(pair.cam1, ToVec(*refined[k]), &xy)) continue;
        uv1[k] = *refined[k];
        x1[k] = xy;
        ok[k] = 1;
      }
    }
    int rejected = 0;
    for (size_t k = 0; k < matches.size(); ++k) {
      TrackedFeature& f = out->features[matches[k].queryIdx];
      if (!ok[k] || !(pair.EpipolarDistancePx(f.xy0, x1[k]) < opt.epipolar_threshold_px) ||
          !depth_ok(f.xy0, x1[k])) {
        ++rejected;
        continue;
      }
      f.has_right = true;
      f.uv1 = ToVec(uv1[k]);
      f.xy1 = x1[k];
    }
    return rejected;
  }

  // Whether this frame runs the extractor: always without LK following, else on the first frame,
  // every describe_interval-th frame and when the tracks thinned out.
  bool DescribeThisFrame() const {
    if (!follow || !have_prev || prev_pyr.empty()) return true;
    if (frames_since_described + 1 >= opt.describe_interval) return true;
    const int tracks = static_cast<int>(std::count_if(prev.id.begin(), prev.id.end(), [](FeatureId id) { return id != 0; }));
    return tracks == 0 || tracks < opt.describe_below_tracked * tracks_when_described;  // none left: at once
  }

  // A frame between descriptor frames: the previous output tracks followed by LK, RANSAC, and
  // their right observations by LK (see the header comment).
  // img, right_img: follow_pre images; net_img: the extractor's left image (kept for refine_lk).
  FeatureFrame FollowFrame(FeatureFrame out, const cv::Mat& img, const cv::Mat& right_img, const cv::Mat& net_img,
                           bool use_right) {
    std::vector<cv::Mat> pyr = BuildLkPyramid(img, opt);
    std::vector<int> src;
    std::vector<cv::Point2f> a, b;
    for (int i = 0; i < prev.feats.size(); ++i) {
      if (prev.id[i] == 0) continue;
      src.push_back(i);
      a.push_back(prev.feats.keypoints[i].pt);
      b.push_back(a.back());
      if (predicted_R) ProjectRotated(*predicted_R, prev.xy[i], cam0, &b.back());  // the initial guess for LK
    }
    predicted_R.reset();
    const std::vector<char> ok = FollowLk(prev_pyr, pyr, a, &b, opt, opt.temporal_back_check);
    // Survivors as a FrameState (their descriptors carried along), then RANSAC on (prev, cur) pairs.
    FrameState moved;
    moved.feats.type = prev.feats.type;
    moved.feats.image_size = prev.feats.image_size;
    std::vector<int> rows;
    std::vector<cv::DMatch> pairs;
    for (size_t k = 0; k < src.size(); ++k) {
      if (!ok[k] || !Inside(b[k], cam0)) continue;
      cv::KeyPoint kp = prev.feats.keypoints[src[k]];
      kp.pt = b[k];
      pairs.emplace_back(src[k], moved.feats.size(), 0.0f);
      moved.feats.keypoints.push_back(kp);
      rows.push_back(src[k]);
    }
    Describe(cam0, &moved);
    const std::vector<char> keep = opt.use_ransac ? Ransac(pairs, moved) : std::vector<char>(pairs.size(), 1);
    FrameState cur;
    cur.feats.type = moved.feats.type;
    cur.feats.image_size = moved.feats.image_size;
    std::vector<int> kept_rows;
    for (size_t k = 0; k < pairs.size(); ++k) {
      if (!moved.valid[k]) continue;
      if (!keep[k]) {
        ++out.num_rejected_ransac;
        continue;
      }
      cur.feats.keypoints.push_back(moved.feats.keypoints[k]);
      kept_rows.push_back(rows[k]);
    }
    cur.feats.descriptors.create(static_cast<int>(kept_rows.size()), prev.feats.descriptors.cols,
                                 prev.feats.descriptors.type());
    for (size_t k = 0; k < kept_rows.size(); ++k) prev.feats.descriptors.row(kept_rows[k]).copyTo(cur.feats.descriptors.row(k));
    Describe(cam0, &cur);
    for (int j = 0; j < cur.feats.size(); ++j) {
      cur.id[j] = prev.id[kept_rows[j]];
      cur.length[j] = prev.length[kept_rows[j]] + 1;
      out.features.push_back(OutputFeature(cur, j));
    }
    if (use_right) {  // right observations by LK from the left image
      std::vector<cv::Point2f> guess;
      for (size_t j = 0; j < out.features.size(); ++j) guess.push_back(StereoGuess(kept_rows[j], out.features[j]));
      out.num_rejected_epipolar = StereoByLk(pyr, right_img, std::move(guess), &out);
      for (size_t j = 0; j < out.features.size(); ++j) {
        cur.has_right[j] = out.features[j].has_right;
        cur.uv1[j] = out.features[j].uv1;
      }
    }
    prev = std::move(cur);
    prev_img = net_img;
    prev_pyr = std::move(pyr);
    ++frames_since_described;
    last_described = false;
    return out;
  }

  // Where stereo LK starts for out feature f, the left keypoint i of prev moved there (-1: a new
  // track): the previous disparity moved with the left observation when i had a right one, else
  // infinite depth (the inter-camera rotation and the right intrinsics applied).
  cv::Point2f StereoGuess(int i, const TrackedFeature& f) const {
    Vec2 guess = f.uv0;
    cv::Point2f uv;
    if (i >= 0 && prev.has_right[i]) guess = prev.uv1[i] + (f.uv0 - ToVec(prev.feats.keypoints[i].pt));
    else if (ProjectRotated(pair.R_10, f.xy0, pair.cam1, &uv)) guess = ToVec(uv);
    return {static_cast<float>(guess.x()), static_cast<float>(guess.y())};
  }

  // Right observations of out->features by LK from the left image, feature j started at
  // guess[j] (replacing any it had). Returns the number rejected by the epipolar / depth check.
  int StereoByLk(const std::vector<cv::Mat>& left_pyr, const cv::Mat& right_img, std::vector<cv::Point2f> pr,
                 FeatureFrame* out) const {
    if (out->features.empty()) return 0;
    const std::vector<cv::Mat> right_pyr = BuildLkPyramid(
        right_img, opt, opt.stereo_back_check ? LkPyramid::kWithDerivatives : LkPyramid::kImagesOnly);
    std::vector<cv::Point2f> pl;
    for (const TrackedFeature& f : out->features)
      pl.emplace_back(static_cast<float>(f.uv0.x()), static_cast<float>(f.uv0.y()));
    const std::vector<char> ok = FollowLk(left_pyr, right_pyr, pl, &pr, opt, opt.stereo_back_check);
    int rejected = 0;
    for (size_t j = 0; j < pl.size(); ++j) {
      TrackedFeature& f = out->features[j];
      f.has_right = false;
      Vec2 xy1;
      if (!ok[j] || !Inside(pr[j], pair.cam1) || !to_normalized(pair.cam1, ToVec(pr[j]), &xy1)) continue;
      if (!(pair.EpipolarDistancePx(f.xy0, xy1) < opt.epipolar_threshold_px) || !InFrontOfBoth(f.xy0, xy1)) {
        ++rejected;
        continue;
      }
      f.has_right = true;
      f.uv1 = ToVec(pr[j]);
      f.xy1 = xy1;
    }
    return rejected;
  }

  // Right observations of a descriptor frame (learned.stereo_matching): descriptor matches,
  // LK from the left point, or LK started at the descriptor match (where there is none, at the
  // previous disparity or infinite depth). left_pyr: LK pyramid of the follow_pre left image.
  // Returns the number of right observations rejected by the epipolar / depth check.
  int DescriptorFrameStereo(const cv::Mat& img, const cv::Mat& gray1, const std::vector<cv::Mat>& left_pyr,
                            const FrameState& cur, const std::vector<int>& from_prev, const std::vector<int>& chosen,
                            FeatureFrame* out) {
    const std::string& how = opt.learned.stereo_matching;
    const cv::Mat right_img = how == "lk" ? cv::Mat() : pre.Apply(gray1);
    const int rejected = how == "lk" ? 0 : MatchStereo(img, right_img, cur, chosen, out);
    if (how == "descriptor") return rejected;
    std::vector<cv::Point2f> guess;
    for (size_t s = 0; s < chosen.size(); ++s) {
      const TrackedFeature& f = out->features[s];
      if (f.has_right) {
        guess.emplace_back(static_cast<float>(f.uv1.x()), static_cast<float>(f.uv1.y()));
      } else {
        const int i = from_prev[chosen[s]];
        guess.push_back(StereoGuess(i >= 0 && prev.id[i] != 0 ? i : -1, f));
      }
    }
    const cv::Mat follow_right = follow_own || right_img.empty() ? follow_pre.Apply(gray1) : right_img;
    return StereoByLk(left_pyr, follow_right, std::move(guess), out);
  }

  FeatureFrame Track(Timestamp t, const cv::Mat& left, const cv::Mat& right) {
    const auto t0 = std::chrono::steady_clock::now();
    FeatureFrame out = TrackUntimed(t, left, right);
    out.timing.geometry_ms = std::max(0.0, MsSince(t0) - out.timing.extract_ms - out.timing.match_ms);
    return out;
  }

  FeatureFrame TrackUntimed(Timestamp t, const cv::Mat& left, const cv::Mat& right) {
    FeatureFrame out;
    out.t = t;
    const cv::Mat gray = CheckedGray(left, cam0, who, "left", t);
    const cv::Mat img = pre.Apply(gray), follow_img = follow_own ? follow_pre.Apply(gray) : img;
    const bool use_right = stereo && !right.empty();
    const cv::Mat gray1 = use_right ? CheckedGray(right, pair.cam1, who, "right", t) : cv::Mat();
    if (!DescribeThisFrame())
      return FollowFrame(std::move(out), follow_img, use_right ? follow_pre.Apply(gray1) : cv::Mat(), img, use_right);
    FrameState cur;
    const auto t_extract = std::chrono::steady_clock::now();
    cur.feats = extractor->Extract(img, opt.match_candidates, mask0);
    out.timing.extract_ms += MsSince(t_extract);
    if (cur.feats.descriptors.rows != cur.feats.size())
      throw DataError(fmt::format("{}: extractor returned {} descriptors for {} keypoints at t={} ns", who,
                                  cur.feats.descriptors.rows, cur.feats.size(), t));
    Describe(cam0, &cur);

    std::vector<int> from_prev(cur.feats.size(), -1);
    if (have_prev && prev.feats.size() > 0 && cur.feats.size() > 0) {
      const cv::Mat allowed = TemporalGate(cur);
      std::vector<cv::DMatch> pairs;
      const auto t_match = std::chrono::steady_clock::now();
      const std::vector<cv::DMatch> matched = temporal->Match(prev.feats, cur.feats, allowed);
      out.timing.match_ms += MsSince(t_match);
      for (const cv::DMatch& m : matched) {
        if (m.queryIdx < 0 || m.queryIdx >= prev.feats.size() || m.trainIdx < 0 || m.trainIdx >= cur.feats.size())
          continue;
        if (!prev.valid[m.queryIdx] || !cur.valid[m.trainIdx]) continue;
        if (!allowed.empty() && !allowed.at<uchar>(m.queryIdx, m.trainIdx)) continue;  // matcher ignored the gate
        pairs.push_back(m);
      }
      const bool skip = opt.skip_ransac_for_learned_matcher && temporal->geometric_quality();
      std::vector<char> keep(pairs.size(), 1);
      if (opt.use_ransac) keep = Ransac(pairs, cur);
      for (size_t k = 0; k < pairs.size(); ++k) {
        if (!keep[k]) {
          ++out.num_rejected_ransac;  // counted also when skipped: how many RANSAC would drop
          if (!skip) continue;
        }
        from_prev[pairs[k].trainIdx] = pairs[k].queryIdx;
      }
    }
    predicted_R.reset();

    const std::vector<int> chosen = Select(from_prev, &cur, &out.num_new);
    if (opt.refine_lk && have_prev && !prev_img.empty()) RefineTemporal(img, from_prev, chosen, &cur);
    out.features.reserve(chosen.size());
    for (int j : chosen) out.features.push_back(OutputFeature(cur, j));
    std::vector<cv::Mat> pyr;  // follow_img's LK pyramid: stereo LK, and the next followed frame's start
    if (follow || opt.learned.stereo_matching != "descriptor") pyr = BuildLkPyramid(follow_img, opt);
    if (use_right) out.num_rejected_epipolar = DescriptorFrameStereo(img, gray1, pyr, cur, from_prev, chosen, &out);
    for (size_t s = 0; s < chosen.size(); ++s) {
      cur.has_right[chosen[s]] = out.features[s].has_right;
      cur.uv1[chosen[s]] = out.features[s].uv1;
    }

    prev = std::move(cur);
    if (opt.refine_lk || follow) prev_img = img;
    if (follow) prev_pyr = std::move(pyr);
    have_prev = true;
    frames_since_described = 0;
    tracks_when_described = static_cast<int>(chosen.size());
    last_described = true;
    return out;
  }
};

MatchingTracker::MatchingTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                 const CameraCalibration* cam1, std::unique_ptr<FeatureExtractor> extractor,
                                 std::unique_ptr<DescriptorMatcher> temporal_matcher,
                                 std::unique_ptr<DescriptorMatcher> stereo_matcher) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("MatchingTracker: frontend options: " + err);
  if (!extractor || !temporal_matcher) throw ConfigError("MatchingTracker: needs an extractor and a temporal matcher");
  impl_ = std::make_unique<Impl>(options, cam0);
  Impl& m = *impl_;
  m.follow = options.describe_interval > 1 || options.describe_below_tracked > 0.0;
  m.who = "MatchingTracker(" + extractor->name() + ")";
  m.extractor = std::move(extractor);
  m.temporal = std::move(temporal_matcher);
  m.stereo_matcher = std::move(stereo_matcher);
  m.to_normalized = RayToNormalized(options.max_ray_angle_deg);
  m.mask0 = DetectionMask(m.cam0, m.to_normalized, options);
  if (cam1 != nullptr && options.stereo) {
    if (!m.stereo_matcher) throw ConfigError("MatchingTracker: stereo is on but no stereo matcher was given");
    m.stereo = true;
    m.pair = StereoPair(cam0, *cam1);
    m.mask1 = DetectionMask(m.pair.cam1, m.to_normalized, options);
  }
}

MatchingTracker::~MatchingTracker() = default;

FeatureFrame MatchingTracker::Track(Timestamp t, const cv::Mat& left, const cv::Mat& right) {
  return impl_->Track(t, left, right);
}

std::string MatchingTracker::name() const { return impl_->extractor->name(); }

void MatchingTracker::SetPredictedRotation(const Mat3& R_Ck_Ckm1) { impl_->predicted_R = R_Ck_Ckm1; }

void MatchingTracker::Reset() {
  impl_->prev = FrameState();
  impl_->prev_img.release();
  impl_->prev_pyr.clear();
  impl_->have_prev = false;
  impl_->last_described = false;
  impl_->predicted_R.reset();
}

const ExtractedFeatures& MatchingTracker::last_left() const { return impl_->prev.feats; }

std::shared_ptr<const ExtractedFeatures> MatchingTracker::LastLeftFeatures() const {
  if (!impl_->have_prev || !impl_->last_described) return nullptr;  // a followed frame extracted nothing
  auto f = std::make_shared<ExtractedFeatures>(impl_->prev.feats);
  f->descriptors = impl_->prev.feats.descriptors.clone();
  f->track_ids = impl_->prev.id;
  return f;
}

}  // namespace dkvins::frontend

#include "loop/loop_detector.h"
#include "core/elapsed.h"

#include <algorithm>
#include <chrono>
#include <climits>

#include <opencv2/calib3d.hpp>

#include "core/error.h"
#include "core/log.h"
#include "loop/epipolar_check.h"

namespace dkvins::loop {


LoopDetector::LoopDetector(const LoopDetectorOptions& options, const CameraCalibration& cam0)
    : options_(options), cam_(cam0) {}

std::vector<std::pair<int, int>> LoopDetector::Match(const LoopKeyframe& a, const LoopKeyframe& b) const {
  std::vector<std::pair<int, int>> out;
  if (a.descriptors.empty() || b.descriptors.empty() || a.descriptors.bits() != b.descriptors.bits()) return out;
  const int words = a.descriptors.words();
  const int max_d = options_.max_hamming * a.descriptors.bits() / 256;
  std::vector<int> best_for_b(b.descriptors.size(), INT_MAX), owner_of_b(b.descriptors.size(), -1);
  // Only descriptors under the same vocabulary node are compared (direct index).
  auto ib = b.fv.begin();
  for (auto ia = a.fv.begin(); ia != a.fv.end(); ++ia) {
    while (ib != b.fv.end() && ib->first < ia->first) ++ib;
    if (ib == b.fv.end()) break;
    if (ib->first != ia->first) continue;
    for (std::uint32_t i : ia->second) {
      int d1 = INT_MAX, d2 = INT_MAX, j1 = -1;
      for (std::uint32_t j : ib->second) {
        const int d = HammingDistance(a.descriptors[i], b.descriptors[j], words);
        if (d < d1) {
          d2 = d1;
          d1 = d;
          j1 = static_cast<int>(j);
        } else if (d < d2) {
          d2 = d;
        }
      }
      if (j1 < 0 || d1 > max_d || (d2 != INT_MAX && d1 > options_.ratio * d2)) continue;
      // One query descriptor per candidate descriptor: keep the closest.
      if (d1 < best_for_b[j1]) {
        best_for_b[j1] = d1;
        owner_of_b[j1] = static_cast<int>(i);
      }
    }
  }
  for (size_t j = 0; j < owner_of_b.size(); ++j)
    if (owner_of_b[j] >= 0) out.emplace_back(owner_of_b[j], static_cast<int>(j));
  return out;
}

std::optional<SE3> LoopDetector::SolvePnp(const LoopKeyframe& a2d, const LoopKeyframe& b3d,
                                          const std::vector<std::pair<int, int>>& ab, int* inliers) const {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const auto& [i, j] : ab) {
    if (!b3d.has_point[j]) continue;
    const Vec3& p = b3d.p_B[j];
    obj.emplace_back(p.x(), p.y(), p.z());
    img.emplace_back(a2d.xy[i].x(), a2d.xy[i].y());
  }
  *inliers = 0;
  if (static_cast<int>(obj.size()) < options_.min_inliers) return std::nullopt;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> idx;
  const double thr = options_.ransac_px / cam_.camera.intrinsics().fx;
  // Fixed RNG inside OpenCV's RANSAC: deterministic for the same input.
  if (!cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, 200, thr, 0.99, idx, cv::SOLVEPNP_EPNP))
    return std::nullopt;
  if (static_cast<int>(idx.size()) < options_.min_inliers) {
    *inliers = static_cast<int>(idx.size());
    return std::nullopt;
  }
  std::vector<cv::Point3d> o2;
  std::vector<cv::Point2d> i2;
  for (int k : idx) {
    o2.push_back(obj[k]);
    i2.push_back(img[k]);
  }
  cv::solvePnP(o2, i2, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  // Count inliers of the refined pose.
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Mat3 Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  const Vec3 te(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  int n = 0;
  for (size_t k = 0; k < obj.size(); ++k) {
    const Vec3 pc = Re * Vec3(obj[k].x, obj[k].y, obj[k].z) + te;
    if (pc.z() <= 0) continue;
    if ((pc.head<2>() / pc.z() - Vec2(img[k].x, img[k].y)).norm() < thr) ++n;
  }
  *inliers = n;
  if (n < options_.min_inliers || !Re.allFinite() || !te.allFinite()) return std::nullopt;
  return SE3(Re, te);  // T_Ca_Bb
}

std::optional<LoopMatch> LoopDetector::Verify(const LoopKeyframe& query, const LoopKeyframe& cand,
                                              std::string* why) const {
  auto fail = [&](const std::string& w) -> std::optional<LoopMatch> {
    if (why) *why = w;
    return std::nullopt;
  };
  auto m = Match(query, cand);
  const int min_matches = std::max(options_.min_matches, options_.min_inliers);
  if (static_cast<int>(m.size()) < min_matches)
    return fail("descriptor matches: " + std::to_string(m.size()) + " < " + std::to_string(min_matches));
  const bool pnp_on_candidate = cand.NumPoints() >= query.NumPoints();
  int matched_3d = 0;
  for (const auto& [i, j] : m) matched_3d += pnp_on_candidate ? cand.has_point[j] : query.has_point[i];
  const auto f = options_.fundamental;
  int epipolar_inliers = -1;
  if (f == FundamentalCheck::kAlways || (f == FundamentalCheck::kAuto && matched_3d < 2 * options_.min_inliers)) {
    std::vector<Vec2> a, b;
    for (const auto& [i, j] : m) {
      a.push_back(query.xy[i]);
      b.push_back(cand.xy[j]);
    }
    const auto e = FundamentalRansac(a, b, cam_.camera.intrinsics().fx, options_.fundamental_px);
    epipolar_inliers = e.inliers;
    if (e.inliers < options_.min_inliers)
      return fail("fundamental: " + std::to_string(e.inliers) + " epipolar inliers < " +
                  std::to_string(options_.min_inliers));
    std::vector<std::pair<int, int>> kept;
    for (size_t k = 0; k < m.size(); ++k)
      if (e.inlier[k]) kept.push_back(m[k]);
    m = std::move(kept);
  }
  const SE3& T_B_C = cam_.T_B_C;
  LoopMatch out;
  out.query = query.id;
  out.candidate = cand.id;
  out.t_query = query.t;
  out.t_candidate = cand.t;
  out.matches = static_cast<int>(m.size());
  out.epipolar_inliers = epipolar_inliers;
  int inl = 0;
  std::optional<SE3> T;
  if (pnp_on_candidate) {
    // Query 2D against candidate 3D: T_Cq_Bc -> T_Bc_Bq = (T_Cq_Bc)^-1 T_C_B.
    T = SolvePnp(query, cand, m, &inl);
    if (T) out.T_candidate_query = T->Inverse() * T_B_C.Inverse();
  } else {
    std::vector<std::pair<int, int>> rev;
    for (const auto& [i, j] : m) rev.emplace_back(j, i);
    T = SolvePnp(cand, query, rev, &inl);  // T_Cc_Bq -> T_Bc_Bq = T_B_C T_Cc_Bq
    if (T) out.T_candidate_query = T_B_C * *T;
  }
  out.inliers = inl;
  if (!T) return fail("PnP: " + std::to_string(inl) + " inliers < " + std::to_string(options_.min_inliers));
  if (out.T_candidate_query.t().norm() > options_.max_translation_m)
    return fail("relative translation: " + std::to_string(out.T_candidate_query.t().norm()) + " m > " +
                std::to_string(options_.max_translation_m));
  return out;
}

std::optional<LoopMatch> LoopDetector::Process(const LoopKeyframe& query, const std::vector<LoopKeyframe>& keyframes,
                                               BowDatabase* db, EntryId max_candidate_exclusive) {
  ++stats_.queries;
  std::optional<LoopMatch> result;
  const auto q0 = std::chrono::steady_clock::now();
  const auto hits = db->Query(query.bow, 0, max_candidate_exclusive, options_.min_score);
  stats_.query_ms.push_back(MsSince(q0));
  if (!hits.empty()) {
    const double best = hits.front().score;
    auto scored = [&](EntryId e) {
      for (const auto& h : hits)
        if (h.entry == e) return true;
      return false;
    };
    int verified_tries = 0;
    int consistent_best = -1;
    for (const auto& h : hits) {
      if (h.score < options_.min_relative_score * best || verified_tries >= options_.max_verify) break;
      const int c = static_cast<int>(h.entry);
      // Neighbours are counted in the database's order, so that keyframes left undescribed
      // (loop.describe_interval_s) do not widen the island.
      const std::int64_t ci = db->InsertionIndex(h.entry);
      const std::int64_t n = static_cast<std::int64_t>(db->Size());
      bool island = false;
      for (int d = -options_.island; d <= options_.island && !island; ++d)
        if (d != 0 && ci + d >= 0 && ci + d < n && scored(db->EntryAt(static_cast<std::size_t>(ci + d)))) island = true;
      bool temporal = false;
      for (int r : recent_candidates_)
        if (std::abs(db->InsertionIndex(r) - ci) <= options_.island) temporal = true;
      if (consistent_best < 0) consistent_best = c;
      if (!island && !temporal) continue;
      ++stats_.candidates;
      ++verified_tries;
      std::string why;
      const auto v0 = std::chrono::steady_clock::now();
      auto v = Verify(query, keyframes.at(c), &why);
      stats_.verify_ms.push_back(MsSince(v0));
      if (v) {
        v->score = h.score;
        ++stats_.verified;
        result = v;
        break;
      }
      ++stats_.rejected;
      stats_.last_rejection = why;
      ++stats_.rejection_reasons[why.substr(0, why.find(':'))];  // every reason is "<stage>: <numbers>"
      spdlog::debug("loop {} -> {} rejected: {}", query.id, c, why);
    }
    recent_candidates_.push_back(consistent_best);
    if (recent_candidates_.size() > 3) recent_candidates_.pop_front();
  }
  db->Add(query.id, query.bow, query.fv);
  return result;
}

}  // namespace dkvins::loop

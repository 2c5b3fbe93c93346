#include "backend/visual_sfm.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <sstream>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"

namespace dkvins::backend {

std::string SfmOptions::Check() const {
  if (!(focal_px > 0)) return "sfm focal_px must be > 0";
  if (!(min_parallax_px >= 0) || !(min_rotation_compensated_parallax_px >= 0)) return "sfm parallax thresholds must be >= 0";
  if (min_correspondences < 8) return "sfm min_correspondences must be >= 8 (five-point RANSAC)";
  if (!(ransac_threshold_px > 0) || !(pnp_ransac_threshold_px > 0)) return "sfm RANSAC thresholds must be > 0";
  if (min_essential_inliers < 5) return "sfm min_essential_inliers must be >= 5";
  if (min_pnp_points < 6) return "sfm min_pnp_points must be >= 6";
  if (!(min_triangulation_angle_deg >= 0 && min_triangulation_angle_deg < 90)) return "sfm min_triangulation_angle_deg must be in [0, 90)";
  if (ba_max_iterations < 0) return "sfm ba_max_iterations must be >= 0";
  if (!(huber_px > 0) || !(max_rms_px > 0)) return "sfm huber_px and max_rms_px must be > 0";
  if (min_points < 3) return "sfm min_points must be >= 3";
  return "";
}

FrameObservations ObservationsOf(const FeatureFrame& frame) {
  FrameObservations o;
  for (const auto& f : frame.features)
    if (f.xy0.allFinite()) o.emplace(f.id, f.xy0);
  return o;
}

std::vector<FrameObservations> ObservationsFromTracks(const FeatureManager& features,
                                                      const std::vector<FrameKey>& window) {
  std::vector<FrameObservations> out(window.size());
  for (const auto& [id, t] : features.tracks())
    for (const auto& o : t.obs) {
      const auto at = std::find(window.begin(), window.end(), o.key);
      if (at != window.end() && o.xy0.allFinite()) out[static_cast<size_t>(at - window.begin())].emplace(id, o.xy0);
    }
  return out;
}

double MeanParallax(const FrameObservations& a, const FrameObservations& b, int* count) {
  double sum = 0.0;
  int n = 0;
  for (const auto& [id, xa] : a) {
    auto it = b.find(id);
    if (it == b.end()) continue;
    sum += (xa - it->second).norm();
    ++n;
  }
  if (count) *count = n;
  return n ? sum / n : 0.0;
}

namespace {

// World (c0) -> camera pose of one frame.
struct CamPose {
  bool solved = false;
  Mat3 R = Mat3::Identity();  // R_C_c0
  Vec3 t = Vec3::Zero();      // t_C_c0
  Vec3 Transform(const Vec3& p) const { return R * p + t; }
};

class Sfm {
 public:
  Sfm(const std::vector<FrameObservations>& frames, const SfmOptions& o) : frames_(frames), o_(o) {
    poses_.resize(frames.size());
  }

  SfmResult Run();

 private:
  bool RelativePose(int l, int n, Mat3* R, Vec3* t, std::string* why) const;
  // Triangulates features not yet triangulated that are seen by >= 2 solved frames.
  int TriangulateNew();
  bool Register(int i, int guess_from, std::string* why);
  // Refines poses_ and points_ (frame `reference` fixed, scaled to |p_c0_CN| = 1), then drops the
  // points that stay far off and measures the rest.
  bool BundleAdjust(std::string* why, SfmResult* r);
  bool SolveBundle(int reference, std::string* why);
  void DropFarPointsAndMeasure(SfmResult* r);

  const std::vector<FrameObservations>& frames_;
  SfmOptions o_;
  std::vector<CamPose> poses_;
  std::map<FeatureId, Vec3> points_;
};

bool Sfm::RelativePose(int l, int n, Mat3* R, Vec3* t, std::string* why) const {
  std::vector<cv::Point2d> pl, pn;
  for (const auto& [id, xl] : frames_[l]) {
    auto it = frames_[n].find(id);
    if (it == frames_[n].end()) continue;
    pl.emplace_back(xl.x(), xl.y());
    pn.emplace_back(it->second.x(), it->second.y());
  }
  if (static_cast<int>(pl.size()) < o_.min_correspondences) {
    *why = "only " + std::to_string(pl.size()) + " correspondences";
    return false;
  }
  // Pure-rotation test first: the best rotation-only fit (Kabsch on the bearings) must leave a
  // median residual of at least the required parallax, whatever the essential matrix says.
  {
    Mat3 H = Mat3::Zero();
    std::vector<Vec3> bl(pl.size()), bn(pl.size());
    for (size_t k = 0; k < pl.size(); ++k) {
      bl[k] = Vec3(pl[k].x, pl[k].y, 1.0).normalized();
      bn[k] = Vec3(pn[k].x, pn[k].y, 1.0).normalized();
      H += bn[k] * bl[k].transpose();
    }
    Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 D = Mat3::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Mat3 Rrot = svd.matrixU() * D * svd.matrixV().transpose();  // b_n ~= Rrot b_l
    std::vector<double> res(pl.size());
    for (size_t k = 0; k < pl.size(); ++k) {
      const Vec3 r = Rrot * bl[k];
      res[k] = r.z() > 1e-6 ? (r.head<2>() / r.z() - Vec2(pn[k].x, pn[k].y)).norm() * o_.focal_px : 1e9;
    }
    std::nth_element(res.begin(), res.begin() + res.size() / 2, res.end());
    const double med = res[res.size() / 2];
    if (med < o_.min_rotation_compensated_parallax_px) {
      std::ostringstream s;
      s.precision(3);
      s << "rotation-compensated parallax " << med << " px (median) < " << o_.min_rotation_compensated_parallax_px
        << " px: a pure rotation explains the motion (too little translation)";
      *why = s.str();
      return false;
    }
  }
  cv::Mat mask;
  const cv::Mat E = cv::findEssentialMat(pl, pn, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.999,
                                         o_.ransac_threshold_px / o_.focal_px, mask);
  if (E.rows != 3 || E.cols != 3) {
    *why = "no essential matrix";
    return false;
  }
  cv::Mat Rc, tc;
  const int good = cv::recoverPose(E, pl, pn, Rc, tc, 1.0, cv::Point2d(0, 0), mask);
  if (good < o_.min_essential_inliers) {
    *why = "only " + std::to_string(good) + " essential inliers in front of both cameras";
    return false;
  }
  cv::cv2eigen(Rc, *R);
  cv::cv2eigen(tc, *t);
  // Rotation-compensated parallax over the inliers: pure rotation leaves none.
  double sum = 0.0;
  int m = 0;
  for (size_t k = 0; k < pl.size(); ++k) {
    if (!mask.at<unsigned char>(static_cast<int>(k))) continue;
    const Vec3 r = *R * Vec3(pl[k].x, pl[k].y, 1.0);
    if (r.z() <= 1e-6) continue;
    sum += (r.head<2>() / r.z() - Vec2(pn[k].x, pn[k].y)).norm();
    ++m;
  }
  const double par = m ? sum / m * o_.focal_px : 0.0;
  if (par < o_.min_rotation_compensated_parallax_px) {
    std::ostringstream s;
    s.precision(3);
    s << "rotation-compensated parallax " << par << " px < " << o_.min_rotation_compensated_parallax_px
      << " px (too little translation, pure rotation?)";
    *why = s.str();
    return false;
  }
  return true;
}

int Sfm::TriangulateNew() {
  const double cos_min = std::cos(o_.min_triangulation_angle_deg * M_PI / 180.0);
  std::map<FeatureId, std::vector<int>> seen;
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (!poses_[i].solved) continue;
    for (const auto& [id, xy] : frames_[i])
      if (!points_.count(id)) seen[id].push_back(static_cast<int>(i));
  }
  int made = 0;
  for (const auto& [id, idx] : seen) {
    if (idx.size() < 2) continue;
    // Ray angle check (in c0) between the first and the most divergent other ray.
    const auto ray = [&](int i) {
      return Vec3(poses_[i].R.transpose() * frames_[i].at(id).homogeneous()).normalized();
    };
    const Vec3 r0 = ray(idx[0]);
    double best = 1.0;
    for (size_t k = 1; k < idx.size(); ++k) best = std::min(best, r0.dot(ray(idx[k])));
    if (best > cos_min) continue;
    // Linear (DLT) triangulation.
    Eigen::MatrixXd A(2 * idx.size(), 4);
    for (size_t k = 0; k < idx.size(); ++k) {
      const CamPose& c = poses_[idx[k]];
      Eigen::Matrix<double, 3, 4> P;
      P.leftCols<3>() = c.R;
      P.col(3) = c.t;
      const Vec2& xy = frames_[idx[k]].at(id);
      A.row(2 * k) = xy.x() * P.row(2) - P.row(0);
      A.row(2 * k + 1) = xy.y() * P.row(2) - P.row(1);
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::Vector4d h = svd.matrixV().col(3);
    if (std::abs(h(3)) < 1e-12) continue;
    const Vec3 p = h.head<3>() / h(3);
    if (!p.allFinite()) continue;
    bool ok = true;
    for (int i : idx) {
      const Vec3 pc = poses_[i].Transform(p);
      if (pc.z() <= 1e-6 || (pc.head<2>() / pc.z() - frames_[i].at(id)).norm() * o_.focal_px > 4.0 * o_.huber_px) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    points_[id] = p;
    ++made;
  }
  return made;
}

bool Sfm::Register(int i, int guess_from, std::string* why) {
  std::vector<cv::Point3d> pts;
  std::vector<cv::Point2d> obs;
  for (const auto& [id, xy] : frames_[i]) {
    auto it = points_.find(id);
    if (it == points_.end()) continue;
    pts.emplace_back(it->second.x(), it->second.y(), it->second.z());
    obs.emplace_back(xy.x(), xy.y());
  }
  if (static_cast<int>(pts.size()) < o_.min_pnp_points) {
    *why = "frame " + std::to_string(i) + " sees only " + std::to_string(pts.size()) + " triangulated points";
    return false;
  }
  cv::Mat R, rvec, tvec;
  cv::eigen2cv(poses_[guess_from].R, R);
  cv::Rodrigues(R, rvec);
  cv::eigen2cv(poses_[guess_from].t, tvec);
  // RANSAC with EPnP minimal solutions, then an iterative refinement on the inliers.
  std::vector<int> inliers;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  bool ok = cv::solvePnPRansac(pts, obs, K, cv::Mat(), rvec, tvec, false, 200, o_.pnp_ransac_threshold_px / o_.focal_px,
                               0.999, inliers, cv::SOLVEPNP_EPNP);
  if (ok && static_cast<int>(inliers.size()) >= o_.min_pnp_points) {
    std::vector<cv::Point3d> ip;
    std::vector<cv::Point2d> io;
    for (int k : inliers) ip.push_back(pts[k]), io.push_back(obs[k]);
    ok = cv::solvePnP(ip, io, K, cv::Mat(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  }
  if (!ok || static_cast<int>(inliers.size()) < o_.min_pnp_points) {
    *why = "PnP failed for frame " + std::to_string(i) + " (" + std::to_string(inliers.size()) + " inliers of " +
           std::to_string(pts.size()) + ")";
    return false;
  }
  cv::Rodrigues(rvec, R);
  Mat3 Re;
  Vec3 te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, te);
  if (!Re.allFinite() || !te.allFinite()) {
    *why = "PnP gave a non-finite pose for frame " + std::to_string(i);
    return false;
  }
  poses_[i].R = Re;
  poses_[i].t = te;
  poses_[i].solved = true;
  return true;
}

// Pinhole reprojection of a c0-frame point into a camera (pose as quaternion xyzw + t),
// residual in pixels.
struct SfmReprojectionCost {
  SfmReprojectionCost(const Vec2& xy, double f) : xy_(xy), f_(f) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* p, T* r) const {
    Eigen::Map<const Eigen::Quaternion<T>> qq(q);
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> tt(t), pp(p);
    const Eigen::Matrix<T, 3, 1> pc = qq * pp + tt;
    r[0] = (pc.x() / pc.z() - T(xy_.x())) * T(f_);
    r[1] = (pc.y() / pc.z() - T(xy_.y())) * T(f_);
    return true;
  }
  Vec2 xy_;
  double f_;
};

// Soft scale gauge: |p_c0_C| = 1 for the newest camera (p = -R^T t), weighted strongly.
struct SfmScaleCost {
  explicit SfmScaleCost(double w) : w_(w) {}
  template <typename T>
  bool operator()(const T* q, const T* t, T* r) const {
    Eigen::Map<const Eigen::Quaternion<T>> qq(q);
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> tt(t);
    r[0] = T(w_) * ((qq.conjugate() * tt).norm() - T(1.0));
    return true;
  }
  double w_;
};

bool Sfm::BundleAdjust(std::string* why, SfmResult* res) {
  if (!SolveBundle(res->reference_frame, why)) return false;
  DropFarPointsAndMeasure(res);
  return true;
}

bool Sfm::SolveBundle(int l, std::string* why) {
  const int n = static_cast<int>(frames_.size());
  std::vector<Eigen::Vector4d> q(n);
  std::vector<Vec3> t(n);
  for (int i = 0; i < n; ++i) {
    q[i] = Quat(poses_[i].R).normalized().coeffs();
    t[i] = poses_[i].t;
  }
  ceres::Problem problem;
  auto* manifold = new ceres::EigenQuaternionManifold();  // owned by the problem
  for (int i = 0; i < n; ++i) {
    problem.AddParameterBlock(q[i].data(), 4, manifold);
    problem.AddParameterBlock(t[i].data(), 3);
  }
  problem.SetParameterBlockConstant(q[l].data());
  problem.SetParameterBlockConstant(t[l].data());
  // Gauge: frame l fixed; the scale by |p_c0_CN| = 1 (fixing all of N's translation would
  // freeze the two-view translation direction and bias the solution).
  const double t_norm = t[n - 1].norm();
  if (!(t_norm > 0)) {
    *why = "zero baseline to the newest frame";
    return false;
  }
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SfmScaleCost, 1, 4, 3>(new SfmScaleCost(1e3 * o_.focal_px)),
                           nullptr, q[n - 1].data(), t[n - 1].data());
  auto* loss = new ceres::HuberLoss(o_.huber_px);  // owned by the problem (shared)
  for (auto& [id, p] : points_)
    for (int i = 0; i < n; ++i) {
      auto it = frames_[i].find(id);
      if (it == frames_[i].end()) continue;
      auto* cost = new ceres::AutoDiffCostFunction<SfmReprojectionCost, 2, 4, 3, 3>(
          new SfmReprojectionCost(it->second, o_.focal_px));
      problem.AddResidualBlock(cost, loss, q[i].data(), t[i].data(), p.data());
    }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = o_.ba_max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) {
    *why = "bundle adjustment failed: " + summary.message;
    return false;
  }
  const double scale = (Quat(q[n - 1]).conjugate() * t[n - 1]).norm();  // ~1 by the gauge; made exact
  if (!(scale > 1e-9) || !std::isfinite(scale)) {
    *why = "bundle adjustment collapsed the baseline";
    return false;
  }
  for (auto& [id, p] : points_) p /= scale;
  for (int i = 0; i < n; ++i) {
    poses_[i].R = Quat(q[i]).normalized().toRotationMatrix();
    poses_[i].t = t[i] / scale;
    if (!poses_[i].R.allFinite() || !t[i].allFinite()) {
      *why = "bundle adjustment gave a non-finite pose";
      return false;
    }
  }
  return true;
}

// Points that stay far off (outliers) or behind a camera are dropped; the RMS of the rest.
void Sfm::DropFarPointsAndMeasure(SfmResult* res) {
  const int n = static_cast<int>(frames_.size());
  double sq = 0.0;
  int m = 0;
  for (auto it = points_.begin(); it != points_.end();) {
    double psq = 0.0, pmax = 0.0;
    int pm = 0;
    bool behind = false;
    for (int i = 0; i < n; ++i) {
      auto o = frames_[i].find(it->first);
      if (o == frames_[i].end()) continue;
      const Vec3 pc = poses_[i].Transform(it->second);
      if (pc.z() <= 1e-6) behind = true;
      const double e2 = (pc.head<2>() / pc.z() - o->second).squaredNorm() * o_.focal_px * o_.focal_px;
      psq += e2;
      pmax = std::max(pmax, e2);
      ++pm;
    }
    if (behind || !it->second.allFinite() || pmax > 16.0 * o_.huber_px * o_.huber_px) {
      it = points_.erase(it);
      continue;
    }
    sq += psq;
    m += pm;
    ++it;
  }
  res->num_observations = m;
  res->rms_px = m ? std::sqrt(sq / m) : 0.0;
}

SfmResult Sfm::Run() {
  SfmResult r;
  const int n = static_cast<int>(frames_.size());
  if (n < 3) {
    r.reason = "visual SfM needs at least 3 frames, got " + std::to_string(n);
    return r;
  }
  // 1. Reference frame: the oldest with enough parallax to the newest and a valid relative pose.
  const int last = n - 1;
  Mat3 R;
  Vec3 t;
  std::string best_why = "no frame has enough parallax to the newest";
  int l = -1;
  bool first_fail = true;
  for (int i = 0; i < last && l < 0; ++i) {
    int count = 0;
    const double par = MeanParallax(frames_[i], frames_[last], &count) * o_.focal_px;
    if (count < o_.min_correspondences || par < o_.min_parallax_px) continue;
    std::string why;
    if (RelativePose(i, last, &R, &t, &why))
      l = i;
    else if (first_fail) {  // report the oldest candidate: it has the most parallax
      best_why = "frame " + std::to_string(i) + " vs newest: " + why;
      first_fail = false;
    }
  }
  if (l < 0) {
    r.reason = best_why;
    return r;
  }
  r.reference_frame = l;
  poses_[l].solved = true;
  poses_[last].R = R;  // R_CN_c0, recoverPose maps points of l into N
  poses_[last].t = t;
  poses_[last].solved = true;
  TriangulateNew();
  // 2. Register the others outward from l.
  std::string why;
  for (int i = l + 1; i < last; ++i) {
    if (!Register(i, i - 1, &why)) {
      r.reason = why;
      return r;
    }
    TriangulateNew();
  }
  for (int i = l - 1; i >= 0; --i) {
    if (!Register(i, i + 1, &why)) {
      r.reason = why;
      return r;
    }
    TriangulateNew();
  }
  if (static_cast<int>(points_.size()) < o_.min_points) {
    r.reason = "only " + std::to_string(points_.size()) + " points triangulated";
    return r;
  }
  // 3. Bundle adjustment.
  if (!BundleAdjust(&why, &r)) {
    r.reason = why;
    return r;
  }
  if (static_cast<int>(points_.size()) < o_.min_points) {
    r.reason = "only " + std::to_string(points_.size()) + " points left after the bundle adjustment";
    return r;
  }
  if (r.rms_px > o_.max_rms_px) {
    r.reason = "bundle adjustment RMS " + std::to_string(r.rms_px) + " px > " + std::to_string(o_.max_rms_px) + " px";
    return r;
  }
  for (const auto& c : poses_) r.T_c0_C.push_back(SE3(Mat3(c.R.transpose()), Vec3(-c.R.transpose() * c.t)));
  r.points_c0 = points_;
  r.ok = true;
  return r;
}

}  // namespace

SfmResult SolveVisualSfm(const std::vector<FrameObservations>& frames, const SfmOptions& options) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("visual SfM options: " + err);
  Sfm sfm(frames, options);
  return sfm.Run();
}

}  // namespace dkvins::backend

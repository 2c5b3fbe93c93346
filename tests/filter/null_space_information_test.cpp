// A feature's null-space rows used without forming them (null_space_information.h): the gate and
// the normal equations against ProjectOutFeature's rows, on a stereo window with the time offset
// and both extrinsics in the state (so that rows touch the clone and extrinsic columns only) and
// one extrinsic translation held (zero columns).
#include "filter/null_space_information.h"

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "filter/ekf_update.h"  // MahalanobisDistance
#include "filter_test_math.h"

namespace dkvins::filter {
namespace {

using test_math::kT_B_C0;
using test_math::kT_B_C1;

// Six clones moving sideways, looking along body x at a point 4 m ahead; P random SPD.
struct Window {
  FilterState s;
  FeatureLinearization f;  // the point's rows before the projection
};

Window StereoWindow(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  Window w;
  FilterState& s = w.s;
  s.td_in_state = true;
  s.T_B_C = {kT_B_C0, kT_B_C1};
  s.extrinsics_in_state = 2;
  s.P = MatX::Identity(kImuDim + s.CalibrationDim(), kImuDim + s.CalibrationDim());
  for (int i = 0; i < 6; ++i) {
    s.imu.t = i;
    s.imu.R_W_B = so3::Exp(Vec3(0.05 * g(rng), 0.05 * g(rng), 0.05 * g(rng)));
    s.imu.p_W = Vec3(0.1 * g(rng), 0.25 * i, 0.1 * g(rng));
    s.imu_fej = s.imu;
    s.AugmentClone();
  }
  s.P = test_math::RandomSpd(s.dim(), rng) * 1e-4;
  const Vec3 p_W(4.0, 0.7, 0.3);
  std::vector<FeatureObservation> obs;
  for (int i = 0; i < 6; ++i)
    for (int cam = 0; cam < 2; ++cam) {
      Vec2 z;
      EXPECT_TRUE(ProjectFeature(s.clones[i].T_W_B, s.T_B_C[cam], p_W, &z));
      obs.push_back({i, cam, z + Vec2(2e-3 * g(rng), 2e-3 * g(rng))});
    }
  EXPECT_TRUE(LinearizeFeature(s, obs, p_W + Vec3(0.01, -0.02, 0.01), false, &w.f));
  w.f.H_x.middleCols<3>(s.ExtrinsicIndex(1) + 3).setZero();  // cam1's translation held
  return w;
}

std::vector<int> CalibrationAndClones(const FilterState& s) {
  std::vector<int> cols;
  for (int c = kImuDim; c < s.dim(); ++c) cols.push_back(c);
  return cols;
}

TEST(NullSpaceInformation, GateEqualsTheMahalanobisDistanceOfTheProjectedRows) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(seed);
    const Window w = StereoWindow(rng);
    FeatureLinearization projected = w.f;
    ProjectOutFeature(&projected);
    const double sigma2 = 1e-6;
    const double expected = MahalanobisDistance(projected.H_x, projected.r, w.s.P, sigma2);
    const SparseFeatureRows rows = MakeSparseFeatureRows(w.f);
    EXPECT_EQ(rows.cols.size(), 2u * kCloneDim - 3 + 6u * kCloneDim);  // extrinsics (less cam1's p), clones
    EXPECT_GT(expected, 1.0);
    EXPECT_NEAR(NullSpaceMahalanobis(rows, w.s.P, sigma2), expected, 1e-9 * expected) << "seed " << seed;
  }
}

TEST(NullSpaceInformation, NormalEquationsEqualThoseOfTheProjectedRows) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(seed);
    const Window w = StereoWindow(rng);
    FeatureLinearization projected = w.f;
    ProjectOutFeature(&projected);
    const std::vector<int> cols = CalibrationAndClones(w.s);
    const MatX H0 = projected.H_x(Eigen::all, cols);
    const MatX A_expected = H0.transpose() * H0;
    const VecX b_expected = H0.transpose() * projected.r;
    std::vector<int> index_of(static_cast<size_t>(w.s.dim()), -1);
    for (size_t k = 0; k < cols.size(); ++k) index_of[static_cast<size_t>(cols[k])] = static_cast<int>(k);
    MatX A = MatX::Zero(cols.size(), cols.size());
    VecX b = VecX::Zero(cols.size());
    AddNullSpaceInformation(MakeSparseFeatureRows(w.f), index_of, &A, &b);
    const MatX A_lower = A.triangularView<Eigen::Lower>();
    const MatX A_expected_lower = A_expected.triangularView<Eigen::Lower>();
    EXPECT_LT((A_lower - A_expected_lower).norm(), 1e-10 * A_expected.norm()) << "seed " << seed;
    EXPECT_LT((b - b_expected).norm(), 1e-10 * b_expected.norm()) << "seed " << seed;
  }
}

TEST(NullSpaceInformation, RowsOutsideTheGivenColumnsAreRejected) {
  std::mt19937 rng(3);
  const Window w = StereoWindow(rng);
  std::vector<int> index_of(static_cast<size_t>(w.s.dim()), -1);
  for (int c = w.s.CloneIndex(0); c < w.s.dim(); ++c) index_of[static_cast<size_t>(c)] = c - w.s.CloneIndex(0);
  MatX A = MatX::Zero(6 * kCloneDim, 6 * kCloneDim);
  VecX b = VecX::Zero(6 * kCloneDim);
  EXPECT_THROW(AddNullSpaceInformation(MakeSparseFeatureRows(w.f), index_of, &A, &b), std::logic_error);
}

}  // namespace
}  // namespace dkvins::filter

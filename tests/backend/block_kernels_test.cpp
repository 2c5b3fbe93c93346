// The 6-wide accumulation kernels of the window linearization: the AVX2 and the portable versions
// give the same bits as the Eigen expressions they replace.
#include "backend/block_kernels.h"

#include <cmath>
#include <cstring>
#include <random>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace dkvins::backend::kernels {
namespace {

using Mat = Eigen::MatrixXd;
using TwoRowJacobian = Eigen::Matrix<double, 2, 6, Eigen::RowMajor>;

struct Inputs {
  Mat H = Mat::Zero(10, 10);  // a 6x6 block at (2, 3) of a larger column-major matrix
  TwoRowJacobian Ja, Jb;
  Eigen::Matrix<double, 6, 1> out, u, v;
  double r0 = 0, r1 = 0;
};

Inputs Random(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-3.0, 3.0);
  Inputs in;
  auto fill = [&](double* p, int n) { for (int k = 0; k < n; ++k) p[k] = d(rng) * std::pow(10.0, d(rng)); };
  fill(in.H.data(), 100);
  fill(in.Ja.data(), 12);
  fill(in.Jb.data(), 12);
  fill(in.out.data(), 6);
  fill(in.u.data(), 6);
  fill(in.v.data(), 6);
  in.r0 = d(rng);
  in.r1 = d(rng);
  return in;
}

bool SameBits(const double* a, const double* b, int n) { return std::memcmp(a, b, sizeof(double) * n) == 0; }

// Runs every kernel on `in` and compares with the Eigen expressions the linearization used.
void ExpectKernelsMatchEigen(const Inputs& in) {
  Mat H = in.H, H_ref = in.H;
  AddTwoRowProduct6x6(&H(2, 3), H.rows(), in.Ja.row(0).data(), in.Ja.row(1).data(), in.Jb.row(0).data(),
                      in.Jb.row(1).data());
  H_ref.block<6, 6>(2, 3).noalias() += in.Ja.transpose().lazyProduct(in.Jb);
  EXPECT_TRUE(SameBits(H.data(), H_ref.data(), 100)) << "J_a^T J_b";

  Eigen::Matrix<double, 6, 1> out = in.out, out_ref = in.out;
  AddTwoRowTimes6(out.data(), in.Ja.row(0).data(), in.Ja.row(1).data(), in.r0, in.r1);
  out_ref += in.Ja.row(0).transpose() * in.r0 + in.Ja.row(1).transpose() * in.r1;
  EXPECT_TRUE(SameBits(out.data(), out_ref.data(), 6)) << "J_a^T r";

  Mat S = in.H, S_ref = in.H;
  SubtractOuter6x6(&S(2, 3), S.rows(), in.u.data(), in.v.data());
  for (int l = 0; l < 6; ++l) S_ref.block<6, 1>(2, 3 + l) -= in.v[l] * in.u;
  EXPECT_TRUE(SameBits(S.data(), S_ref.data(), 100)) << "u v^T";
  EXPECT_NE(H(2, 3), in.H(2, 3));  // the block was written
  EXPECT_EQ(H(1, 3), in.H(1, 3));  // nothing outside it
  EXPECT_EQ(H(8, 3), in.H(8, 3));
  EXPECT_EQ(S(2, 9), in.H(2, 9));
}

TEST(BlockKernels, LoadTimeChoiceGivesTheBitsOfTheEigenExpressions) {
  ForcePortable(false);
  for (unsigned seed = 1; seed <= 20; ++seed) ExpectKernelsMatchEigen(Random(seed));
}

TEST(BlockKernels, PortableVersionGivesTheBitsOfTheEigenExpressions) {
  ForcePortable(true);
  EXPECT_FALSE(UsingAvx2());
  for (unsigned seed = 1; seed <= 20; ++seed) ExpectKernelsMatchEigen(Random(seed));
  ForcePortable(false);
}

TEST(BlockKernels, Avx2RunsWhereTheCpuHasIt) {
#if defined(__GNUC__) && defined(__x86_64__)
  ForcePortable(false);
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: only the portable kernels run";
  EXPECT_TRUE(UsingAvx2());
#else
  GTEST_SKIP() << "AVX2 kernels exist on x86-64 GCC builds only";
#endif
}

}  // namespace
}  // namespace dkvins::backend::kernels

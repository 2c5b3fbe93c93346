// Checks a cost function's analytic Jacobians against central differences, block by block.
// 7-double blocks are poses: perturbed through PoseManifold::Plus, compared on the first 6
// columns (the 7th must be zero). Other blocks are perturbed additively.
#pragma once
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "core/pose_manifold.h"

namespace dkvins::backend::test {

inline void ExpectJacobiansMatchNumeric(const ceres::CostFunction& f, std::vector<std::vector<double>> values,
                                        double tol = 1e-6, double eps = 1e-6) {
  const int nr = f.num_residuals();
  const auto& sizes = f.parameter_block_sizes();
  ASSERT_EQ(sizes.size(), values.size());
  auto eval = [&](const std::vector<std::vector<double>>& v, std::vector<double>* r, std::vector<std::vector<double>>* J) {
    std::vector<const double*> p;
    for (auto& b : v) p.push_back(b.data());
    r->assign(nr, 0.0);
    std::vector<double*> jp;
    if (J) {
      J->resize(v.size());
      for (size_t i = 0; i < v.size(); ++i) {
        (*J)[i].assign(nr * sizes[i], 0.0);
        jp.push_back((*J)[i].data());
      }
    }
    ASSERT_TRUE(f.Evaluate(p.data(), r->data(), J ? jp.data() : nullptr));
  };
  std::vector<double> r0;
  std::vector<std::vector<double>> J;
  eval(values, &r0, &J);
  PoseManifold manifold;
  for (size_t b = 0; b < values.size(); ++b) {
    const bool pose = sizes[b] == 7;
    const int tangent = pose ? 6 : sizes[b];
    for (int k = 0; k < tangent; ++k) {
      std::vector<double> rp, rm;
      for (int sign : {+1, -1}) {
        auto v = values;
        if (pose) {
          double d[6] = {0, 0, 0, 0, 0, 0};
          d[k] = sign * eps;
          manifold.Plus(values[b].data(), d, v[b].data());
        } else {
          v[b][k] += sign * eps;
        }
        eval(v, sign > 0 ? &rp : &rm, nullptr);
      }
      for (int i = 0; i < nr; ++i) {
        const double numeric = (rp[i] - rm[i]) / (2 * eps);
        const double analytic = J[b][i * sizes[b] + k];
        EXPECT_NEAR(analytic, numeric, tol * std::max(1.0, std::abs(numeric)))
            << "block " << b << " residual " << i << " column " << k;
      }
    }
    if (pose) {
      for (int i = 0; i < nr; ++i) EXPECT_EQ(J[b][i * 7 + 6], 0.0) << "7th column of pose block " << b;
    }
  }
}

}  // namespace dkvins::backend::test

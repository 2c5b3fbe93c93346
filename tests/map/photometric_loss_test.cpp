// L1 + D-SSIM loss and its gradient against central differences; PSNR/SSIM known values.
#include "map/photometric_loss.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::map {
namespace {

Image RandomImage(int w, int h, int c, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  Image img(w, h, c);
  for (double& v : img.data) v = u(rng);
  return img;
}

TEST(MapPhotometricLoss, SsimOfImageWithItselfIsOneAndPsnrInfinite) {
  const Image a = RandomImage(20, 15, 1, 1);
  EXPECT_NEAR(Ssim(a, a, LossOptions{}), 1.0, 1e-12);
  EXPECT_TRUE(std::isinf(Psnr(a, a)));
}

TEST(MapPhotometricLoss, PsnrOfConstantOffset) {
  Image a(10, 10, 1, 0.5), b(10, 10, 1, 0.6);
  EXPECT_NEAR(Psnr(a, b), 20.0, 1e-9);  // MSE 0.01
}

TEST(MapPhotometricLoss, SsimGradientMatchesFiniteDifferences) {
  const Image a = RandomImage(17, 13, 2, 2), b = RandomImage(17, 13, 2, 3);
  Image grad;
  Ssim(a, b, LossOptions{}, &grad);
  const double h = 1e-6;
  for (size_t i = 0; i < a.data.size(); i += 7) {
    Image p = a, m = a;
    p.data[i] += h;
    m.data[i] -= h;
    const double numeric = (Ssim(p, b, LossOptions{}) - Ssim(m, b, LossOptions{})) / (2 * h);
    EXPECT_NEAR(grad.data[i], numeric, 1e-7 + 1e-5 * std::abs(numeric)) << "pixel " << i;
  }
}

TEST(MapPhotometricLoss, TrainingLossGradientMatchesFiniteDifferences) {
  const Image a = RandomImage(12, 11, 1, 4), b = RandomImage(12, 11, 1, 5);
  LossOptions o;
  Image grad;
  const double loss = PhotometricLoss(a, b, o, &grad);
  EXPECT_GT(loss, 0);
  const double h = 1e-7;
  for (size_t i = 0; i < a.data.size(); i += 5) {
    Image p = a, m = a;
    p.data[i] += h;
    m.data[i] -= h;
    const double numeric = (PhotometricLoss(p, b, o) - PhotometricLoss(m, b, o)) / (2 * h);
    EXPECT_NEAR(grad.data[i], numeric, 1e-6) << "pixel " << i;
  }
}

TEST(MapPhotometricLoss, MismatchedShapesAreAnError) {
  EXPECT_THROW(L1(Image(4, 4, 1), Image(4, 5, 1)), Error);
}

}  // namespace
}  // namespace dkvins::map

#include "map/photometric_loss.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace dkvins::map {

std::string LossOptions::Check() const {
  if (!(lambda_dssim >= 0 && lambda_dssim <= 1)) return "lambda_dssim must be in [0, 1]";
  if (ssim_window < 1 || ssim_window % 2 == 0) return "ssim_window must be odd and >= 1";
  if (!(ssim_sigma > 0)) return "ssim_sigma must be > 0";
  return "";
}

namespace {

void CheckShapes(const Image& a, const Image& b, const char* what) {
  if (!a.SameShape(b) || a.data.empty())
    throw Error(std::string(what) + ": images differ in shape or are empty (" + std::to_string(a.width) + "x" +
                std::to_string(a.height) + "x" + std::to_string(a.channels) + " vs " + std::to_string(b.width) + "x" +
                std::to_string(b.height) + "x" + std::to_string(b.channels) + ")");
}

std::vector<double> GaussianKernel(int size, double sigma) {
  std::vector<double> k(size);
  const int r = size / 2;
  double sum = 0;
  for (int i = 0; i < size; ++i) sum += k[i] = std::exp(-0.5 * (i - r) * (i - r) / (sigma * sigma));
  for (double& v : k) v /= sum;
  return k;
}

// Separable filtering of one w x h plane with zero padding ("same" size). The kernel is
// symmetric, so this is its own adjoint.
std::vector<double> Blur(const double* in, int w, int h, const std::vector<double>& k) {
  const int r = static_cast<int>(k.size()) / 2;
  std::vector<double> tmp(size_t(w) * h, 0.0), out(size_t(w) * h, 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = std::max(-r, -x); i <= std::min(r, w - 1 - x); ++i) s += k[i + r] * in[size_t(y) * w + x + i];
      tmp[size_t(y) * w + x] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = std::max(-r, -y); i <= std::min(r, h - 1 - y); ++i) s += k[i + r] * tmp[size_t(y + i) * w + x];
      out[size_t(y) * w + x] = s;
    }
  return out;
}

constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;

}  // namespace

double Ssim(const Image& a, const Image& b, const LossOptions& o, Image* grad_a) {
  CheckShapes(a, b, "SSIM");
  const std::vector<double> k = GaussianKernel(o.ssim_window, o.ssim_sigma);
  const int w = a.width, h = a.height;
  const size_t n = a.pixels();
  const double norm = 1.0 / double(n * a.channels);
  if (grad_a) *grad_a = Image(w, h, a.channels);
  double total = 0;
  std::vector<double> xx(n), yy(n), xy(n);
  for (int c = 0; c < a.channels; ++c) {
    const double* x = &a.data[c * n];
    const double* y = &b.data[c * n];
    for (size_t i = 0; i < n; ++i) {
      xx[i] = x[i] * x[i];
      yy[i] = y[i] * y[i];
      xy[i] = x[i] * y[i];
    }
    const auto mx = Blur(x, w, h, k), my = Blur(y, w, h, k);
    const auto exx = Blur(xx.data(), w, h, k), eyy = Blur(yy.data(), w, h, k), exy = Blur(xy.data(), w, h, k);
    std::vector<double> d_mu(n), d_sxx(n), d_sxy(n);
    for (size_t i = 0; i < n; ++i) {
      const double sxx = exx[i] - mx[i] * mx[i], syy = eyy[i] - my[i] * my[i], sxy = exy[i] - mx[i] * my[i];
      const double A1 = 2 * mx[i] * my[i] + kC1, A2 = 2 * sxy + kC2;
      const double B1 = mx[i] * mx[i] + my[i] * my[i] + kC1, B2 = sxx + syy + kC2;
      const double S = A1 * A2 / (B1 * B2);
      total += S;
      // Partials of S with mu_x, s_xx, s_xy independent, folded into the blurred moments.
      const double dS_dmu = 2 * my[i] * A2 / (B1 * B2) - S * 2 * mx[i] / B1;
      const double dS_dsxx = -S / B2;
      const double dS_dsxy = 2 * A1 / (B1 * B2);
      d_mu[i] = dS_dmu - 2 * mx[i] * dS_dsxx - my[i] * dS_dsxy;
      d_sxx[i] = dS_dsxx;
      d_sxy[i] = dS_dsxy;
    }
    if (grad_a) {
      const auto g_mu = Blur(d_mu.data(), w, h, k), g_sxx = Blur(d_sxx.data(), w, h, k),
                 g_sxy = Blur(d_sxy.data(), w, h, k);
      double* g = &grad_a->data[c * n];
      for (size_t i = 0; i < n; ++i) g[i] = norm * (g_mu[i] + 2 * x[i] * g_sxx[i] + y[i] * g_sxy[i]);
    }
  }
  return total * norm;
}

double L1(const Image& a, const Image& b, Image* grad_a) {
  CheckShapes(a, b, "L1");
  const double norm = 1.0 / double(a.data.size());
  if (grad_a) *grad_a = Image(a.width, a.height, a.channels);
  double s = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const double d = a.data[i] - b.data[i];
    s += std::abs(d);
    if (grad_a) grad_a->data[i] = d > 0 ? norm : (d < 0 ? -norm : 0.0);
  }
  return s * norm;
}

double PhotometricLoss(const Image& rendered, const Image& target, const LossOptions& o, Image* grad) {
  if (const std::string err = o.Check(); !err.empty()) throw ConfigError("map loss options: " + err);
  Image g_l1, g_ssim;
  const double l1 = L1(rendered, target, grad ? &g_l1 : nullptr);
  const double ssim = o.lambda_dssim > 0 ? Ssim(rendered, target, o, grad ? &g_ssim : nullptr) : 1.0;
  if (grad) {
    *grad = Image(rendered.width, rendered.height, rendered.channels);
    for (size_t i = 0; i < grad->data.size(); ++i)
      grad->data[i] = (1 - o.lambda_dssim) * g_l1.data[i] - (o.lambda_dssim > 0 ? o.lambda_dssim * g_ssim.data[i] : 0);
  }
  return (1 - o.lambda_dssim) * l1 + o.lambda_dssim * (1 - ssim);
}

double Psnr(const Image& rendered, const Image& target) {
  CheckShapes(rendered, target, "PSNR");
  double se = 0;
  for (size_t i = 0; i < rendered.data.size(); ++i) {
    const double d = std::clamp(rendered.data[i], 0.0, 1.0) - target.data[i];
    se += d * d;
  }
  const double mse = se / double(rendered.data.size());
  return mse > 0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
}

}  // namespace dkvins::map

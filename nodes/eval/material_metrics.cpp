#include "eval/material_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include <tbb/parallel_for.h>

namespace iif {
namespace {

void check_same(const Image& a, const Image& b, const char* what) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels)
    throw std::invalid_argument(std::string(what) + ": images differ in size (" + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + "x" + std::to_string(a.channels) + " vs " +
                                std::to_string(b.width) + "x" + std::to_string(b.height) + "x" +
                                std::to_string(b.channels) + ")");
}

// Separable Gaussian filter of one channel plane (scipy.ndimage.gaussian_filter's sums), computed
// only where the window of radius r lies inside the image: x in [r, w - r), y in [r, h - r); the
// other entries of the result are 0. SSIM averages exactly those pixels (scikit-image crops the
// border), and there scipy's 'reflect' border mode never applies, so each value is the same sum
// in the same order as the full filter's. The vertical pass runs along rows (x innermost) so it
// vectorises; per output value the taps still add in order j = -r .. r.
std::vector<double> gaussian_filter(const std::vector<double>& in, int w, int h, const std::vector<double>& k) {
  const int r = int(k.size() / 2);
  std::vector<double> tmp(in.size(), 0.0), out(in.size(), 0.0);
  if (w <= 2 * r || h <= 2 * r) return out;
  for (int y = 0; y < h; ++y) {
    const double* row = in.data() + size_t(y) * w;
    double* t = tmp.data() + size_t(y) * w;
    for (int x = r; x < w - r; ++x) {
      double s = 0;
      for (int j = -r; j <= r; ++j) s += k[j + r] * row[x + j];
      t[x] = s;
    }
  }
  for (int y = r; y < h - r; ++y) {
    double* o = out.data() + size_t(y) * w;
    for (int j = -r; j <= r; ++j) {
      const double kj = k[j + r];
      const double* t = tmp.data() + size_t(y + j) * w;
      for (int x = r; x < w - r; ++x) o[x] += kj * t[x];
    }
  }
  return out;
}

}  // namespace

Image quantize_8bit(const Image& im) {
  Image q = im;
  for (float& v : q.data) {
    const float c = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
    v = std::round(c * 255.0f) / 255.0f;
  }
  return q;
}

double mse(const Image& a, const Image& b) {
  check_same(a, b, "mse");
  if (a.data.empty()) return 0;
  double s = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const double d = double(a.data[i]) - double(b.data[i]);
    s += d * d;
  }
  return s / double(a.data.size());
}

double psnr_from_mse(double m) {
  if (!(m > 0)) return kPsnrCap;
  return std::min(kPsnrCap, 10.0 * std::log10(1.0 / m));
}

double psnr(const Image& a, const Image& b) { return psnr_from_mse(mse(a, b)); }

namespace {

// SSIM's window (sigma 1.5, truncate 3.5: 11 taps) and constants, shared by ssim and ssim_debiased.
constexpr double kSsimC1 = 0.01 * 0.01, kSsimC2 = 0.03 * 0.03;

std::vector<double> ssim_window() {
  constexpr double sigma = 1.5, truncate = 3.5;
  const int r = int(truncate * sigma + 0.5);  // 5: an 11-tap window
  std::vector<double> k(2 * r + 1);
  double ks = 0;
  for (int i = -r; i <= r; ++i) ks += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : k) v /= ks;
  return k;
}

}  // namespace

double ssim(const Image& a, const Image& b) {
  check_same(a, b, "ssim");
  const std::vector<double> k = ssim_window();
  const int r = int(k.size() / 2);
  const double C1 = kSsimC1, C2 = kSsimC2;
  const int w = a.width, h = a.height;
  if (w <= 2 * r || h <= 2 * r) throw std::invalid_argument("ssim: image smaller than the 11x11 window");
  double total = 0;
  const size_t n = size_t(w) * h;
  for (int c = 0; c < a.channels; ++c) {
    std::vector<double> x(n), y(n), xx(n), yy(n), xy(n);
    for (size_t p = 0; p < n; ++p) {
      x[p] = a.data[p * a.channels + c];
      y[p] = b.data[p * b.channels + c];
      xx[p] = x[p] * x[p], yy[p] = y[p] * y[p], xy[p] = x[p] * y[p];
    }
    auto ux = gaussian_filter(x, w, h, k), uy = gaussian_filter(y, w, h, k);
    auto uxx = gaussian_filter(xx, w, h, k), uyy = gaussian_filter(yy, w, h, k), uxy = gaussian_filter(xy, w, h, k);
    double sum = 0;
    for (int py = r; py < h - r; ++py)
      for (int px = r; px < w - r; ++px) {
        const size_t p = size_t(py) * w + px;
        const double vx = uxx[p] - ux[p] * ux[p], vy = uyy[p] - uy[p] * uy[p], vxy = uxy[p] - ux[p] * uy[p];
        const double num = (2 * ux[p] * uy[p] + C1) * (2 * vxy + C2);
        const double den = (ux[p] * ux[p] + uy[p] * uy[p] + C1) * (vx + vy + C2);
        sum += num / den;
      }
    total += sum / (double(w - 2 * r) * double(h - 2 * r));
  }
  return total / a.channels;
}

Image scale_to_truth(const Image& pred, const Image& truth) {
  check_same(pred, truth, "scale_to_truth");
  Image out = pred;
  for (int c = 0; c < pred.channels; ++c) {
    double sp = 0, st = 0;
    for (size_t p = 0; p < pred.pixels(); ++p) {
      sp += pred.data[p * pred.channels + c];
      st += truth.data[p * truth.channels + c];
    }
    if (!(sp > 0)) continue;
    const double f = st / sp;
    for (size_t p = 0; p < pred.pixels(); ++p) {
      float& v = out.data[p * out.channels + c];
      v = float(std::clamp(double(v) * f, 0.0, 1.0));
    }
  }
  return out;
}

namespace {

// One object's normal equations of the 3x4 affine: sums of x x^T and x y^T, x = (r, g, b, 1).
struct AffineNormal {
  double XtX[16] = {0}, XtY[12] = {0};
  void add(const AffineNormal& o) {
    for (int i = 0; i < 16; ++i) XtX[i] += o.XtX[i];
    for (int i = 0; i < 12; ++i) XtY[i] += o.XtY[i];
  }
};

int32_t object_at(const std::vector<int32_t>* objects, size_t p) {
  return objects == nullptr || objects->empty() ? 0 : (*objects)[p];
}

// One view's normal equations per object, in object order.
std::map<int32_t, AffineNormal> view_normals(const Image& pred, const Image& truth, const std::vector<int32_t>* objects) {
  check_same(pred, truth, "fit_object_affines");
  if (pred.channels != 3) throw std::invalid_argument("fit_object_affines: expected RGB images");
  if (objects != nullptr && !objects->empty() && objects->size() != pred.pixels())
    throw std::invalid_argument("fit_object_affines: object map size differs from the image");
  std::map<int32_t, AffineNormal> eq;
  int32_t last_object = -1;
  AffineNormal* e = nullptr;
  for (size_t p = 0; p < pred.pixels(); ++p) {
    const int32_t o = object_at(objects, p);
    if (o < 0) continue;
    if (e == nullptr || o != last_object) {  // neighbouring pixels mostly share their object
      e = &eq[o];
      last_object = o;
    }
    const double x[4] = {pred.data[p * 3], pred.data[p * 3 + 1], pred.data[p * 3 + 2], 1.0};
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) e->XtX[i * 4 + j] += x[i] * x[j];
      for (int c = 0; c < 3; ++c) e->XtY[i * 3 + c] += x[i] * truth.data[p * 3 + c];
    }
  }
  return eq;
}

// Solves one object's 4x4 normal equations (Gaussian elimination with partial pivoting). A tiny
// ridge keeps flat (rank-deficient) objects solvable; it does not bias well-posed fits.
std::array<double, 12> solve_affine(const AffineNormal& e) {
  double M[4][7];
  const double ridge = 1e-9 * (e.XtX[15] + 1.0);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) M[i][j] = e.XtX[i * 4 + j] + (i == j ? ridge : 0.0);
    for (int c = 0; c < 3; ++c) M[i][4 + c] = e.XtY[i * 3 + c];
  }
  for (int col = 0; col < 4; ++col) {
    int piv = col;
    for (int i = col + 1; i < 4; ++i)
      if (std::fabs(M[i][col]) > std::fabs(M[piv][col])) piv = i;
    std::swap(M[col], M[piv]);
    const double d = M[col][col];
    if (std::fabs(d) < 1e-300) continue;
    for (int i = 0; i < 4; ++i) {
      if (i == col) continue;
      const double f = M[i][col] / d;
      for (int j = col; j < 7; ++j) M[i][j] -= f * M[col][j];
    }
  }
  std::array<double, 12> W{};
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) W[i * 3 + c] = std::fabs(M[i][i]) > 1e-300 ? M[i][4 + c] / M[i][i] : 0.0;
  return W;
}

}  // namespace

ObjectAffines fit_object_affines(const std::vector<const Image*>& pred, const std::vector<const Image*>& truth,
                                 const std::vector<const std::vector<int32_t>*>& objects) {
  if (pred.size() != truth.size() || pred.size() != objects.size())
    throw std::invalid_argument("fit_object_affines: view counts differ");
  std::vector<std::map<int32_t, AffineNormal>> per_view(pred.size());
  tbb::parallel_for(size_t(0), pred.size(), [&](size_t v) { per_view[v] = view_normals(*pred[v], *truth[v], objects[v]); });
  std::map<int32_t, AffineNormal> eq;  // summed in view order: deterministic
  for (const auto& view : per_view)
    for (const auto& [o, e] : view) eq[o].add(e);
  ObjectAffines fit;
  for (const auto& [o, e] : eq) fit.weights[o] = solve_affine(e);
  return fit;
}

Image ObjectAffines::apply(const Image& pred, const std::vector<int32_t>* objects) const {
  Image out = pred;
  const std::array<double, 12>* W = nullptr;
  int32_t last_object = -1;
  for (size_t p = 0; p < pred.pixels(); ++p) {
    const int32_t o = object_at(objects, p);
    if (o < 0) continue;
    if (W == nullptr || o != last_object) {
      auto it = weights.find(o);
      if (it == weights.end()) throw std::invalid_argument("ObjectAffines::apply: object " + std::to_string(o) + " was not fitted");
      W = &it->second;
      last_object = o;
    }
    const double x[4] = {pred.data[p * 3], pred.data[p * 3 + 1], pred.data[p * 3 + 2], 1.0};
    for (int c = 0; c < 3; ++c) {
      double s = 0;
      for (int i = 0; i < 4; ++i) s += (*W)[i * 3 + c] * x[i];
      out.data[p * 3 + c] = float(std::clamp(s, 0.0, 1.0));
    }
  }
  return out;
}

ImageScores score(const Image& pred, const Image& truth) {
  const Image a = quantize_8bit(pred), b = quantize_8bit(truth);
  ImageScores s;
  s.l2 = mse(a, b);
  s.psnr = psnr_from_mse(s.l2);
  s.ssim = ssim(a, b);
  return s;
}

double mse_debiased(const Image& a, const Image& b, const Image& truth) {
  check_same(a, b, "mse_debiased");
  check_same(a, truth, "mse_debiased");
  if (a.data.empty()) return 0;
  double s = 0;
  for (size_t i = 0; i < a.data.size(); ++i)
    s += (double(a.data[i]) - double(truth.data[i])) * (double(b.data[i]) - double(truth.data[i]));
  return s / double(a.data.size());
}

double ssim_debiased(const Image& a, const Image& b, const Image& truth) {
  check_same(a, b, "ssim_debiased");
  check_same(a, truth, "ssim_debiased");
  const std::vector<double> k = ssim_window();
  const int r = int(k.size() / 2);
  const int w = a.width, h = a.height;
  if (w <= 2 * r || h <= 2 * r) throw std::invalid_argument("ssim_debiased: image smaller than the 11x11 window");
  double total = 0;
  const size_t n = size_t(w) * h;
  for (int c = 0; c < a.channels; ++c) {
    std::vector<double> pa(n), pb(n), m(n), y(n), ab(n), yy(n), my(n);
    for (size_t p = 0; p < n; ++p) {
      pa[p] = a.data[p * a.channels + c];
      pb[p] = b.data[p * b.channels + c];
      y[p] = truth.data[p * truth.channels + c];
      m[p] = 0.5 * (pa[p] + pb[p]);
      ab[p] = pa[p] * pb[p], yy[p] = y[p] * y[p], my[p] = m[p] * y[p];
    }
    auto ua = gaussian_filter(pa, w, h, k), ub = gaussian_filter(pb, w, h, k), um = gaussian_filter(m, w, h, k);
    auto uy = gaussian_filter(y, w, h, k), uab = gaussian_filter(ab, w, h, k);
    auto uyy = gaussian_filter(yy, w, h, k), umy = gaussian_filter(my, w, h, k);
    double sum = 0;
    for (int py = r; py < h - r; ++py)
      for (int px = r; px < w - r; ++px) {
        const size_t p = size_t(py) * w + px;
        // (G*a)(G*b) and G*(ab) have the noise-free mean² and second moment as expectations
        // (a, b independent); the cross moment with the fixed truth needs no correction.
        const double mx2 = std::max(0.0, ua[p] * ub[p]);
        const double vx = std::max(0.0, uab[p] - ua[p] * ub[p]);
        const double vy = uyy[p] - uy[p] * uy[p], vxy = umy[p] - um[p] * uy[p];
        const double num = (2 * um[p] * uy[p] + kSsimC1) * (2 * vxy + kSsimC2);
        const double den = (mx2 + uy[p] * uy[p] + kSsimC1) * (vx + vy + kSsimC2);
        sum += num / den;
      }
    total += sum / (double(w - 2 * r) * double(h - 2 * r));
  }
  return total / a.channels;
}

ImageScores score_debiased_estimates(const Image& a, const Image& b, const Image& truth) {
  const Image qt = quantize_8bit(truth);
  ImageScores s;
  s.l2 = mse_debiased(a, b, qt);
  s.psnr = psnr_from_mse(s.l2);
  s.ssim = ssim_debiased(a, b, qt);
  return s;
}

ImageScores score_debiased(const Image& a, const Image& b, const Image& truth) {
  return score_debiased_estimates(quantize_8bit(a), quantize_8bit(b), truth);
}

Image jackknife_corrected(const Image& g_mean, const Image& g_p, const Image& g_q) {
  check_same(g_mean, g_p, "jackknife_corrected");
  check_same(g_mean, g_q, "jackknife_corrected");
  Image out = g_mean;
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = 2.0f * g_mean.data[i] - 0.5f * (g_p.data[i] + g_q.data[i]);
  return out;
}

}  // namespace iif

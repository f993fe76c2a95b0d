#include "synth/calibration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/image_io.h"

namespace iif::synth {

double mse8(const Image& p, const Image& t) {
  if (!p.same_size(t) || p.channels != t.channels) throw std::invalid_argument("mse8: image shapes differ");
  double sum = 0;
  for (size_t i = 0; i < p.data.size(); ++i) {
    double d = (double(quantize8(p.data[i])) - double(quantize8(t.data[i]))) / 255.0;
    sum += d * d;
  }
  return p.data.empty() ? 0.0 : sum / double(p.data.size());
}

double psnr8(const Image& p, const Image& t) {
  double m = mse8(p, t);
  return m <= 0 ? 100.0 : -10.0 * std::log10(m);
}

Image to_float(const ImageU8& b) {
  Image f(b.width, b.height, b.channels);
  for (size_t i = 0; i < b.data.size(); ++i) f.data[i] = float(b.data[i]) / 255.0f;
  return f;
}

namespace {

// Solves the symmetric positive-definite system M x = r (n <= 4) by Gaussian elimination
// with partial pivoting.
template <int N>
void solve(double (&M)[N][N], double (&r)[N]) {
  for (int c = 0; c < N; ++c) {
    int piv = c;
    for (int i = c + 1; i < N; ++i)
      if (std::fabs(M[i][c]) > std::fabs(M[piv][c])) piv = i;
    for (int j = 0; j < N; ++j) std::swap(M[c][j], M[piv][j]);
    std::swap(r[c], r[piv]);
    for (int i = c + 1; i < N; ++i) {
      double f = M[i][c] / M[c][c];
      for (int j = c; j < N; ++j) M[i][j] -= f * M[c][j];
      r[i] -= f * r[c];
    }
  }
  for (int c = N - 1; c >= 0; --c) {
    for (int j = c + 1; j < N; ++j) r[c] -= M[c][j] * r[j];
    r[c] /= M[c][c];
  }
}

template <int C>
void fit(const Image& p, const Image& t, const std::vector<int32_t>& ids, Image& out) {
  constexpr int N = C + 1;
  struct Acc {
    double xtx[N][N] = {};
    double xty[C][N] = {};
  };
  std::map<int32_t, Acc> acc;
  const size_t n = p.pixels();
  auto features = [&](size_t i, double (&f)[N]) {
    for (int c = 0; c < C; ++c) f[c] = quantize8(p.data[i * C + c]) / 255.0;
    f[C] = 1.0;
  };
  for (size_t i = 0; i < n; ++i) {
    if (ids[i] < 0) continue;
    Acc& a = acc[ids[i]];
    double f[N];
    features(i, f);
    for (int r = 0; r < N; ++r) {
      for (int s = 0; s < N; ++s) a.xtx[r][s] += f[r] * f[s];
      for (int c = 0; c < C; ++c) a.xty[c][r] += f[r] * (quantize8(t.data[i * C + c]) / 255.0);
    }
  }
  std::map<int32_t, std::array<std::array<double, N>, C>> maps;
  for (auto& [id, a] : acc) {
    double count = a.xtx[C][C];
    for (int c = 0; c < C; ++c) {
      double M[N][N], r[N];
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < N; ++j) M[i][j] = a.xtx[i][j];
        M[i][i] += 1e-6 * count;  // ridge
        r[i] = a.xty[c][i];
      }
      solve<N>(M, r);
      for (int i = 0; i < N; ++i) maps[id][c][i] = r[i];
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (ids[i] < 0) continue;
    const auto& m = maps[ids[i]];
    double f[N];
    features(i, f);
    for (int c = 0; c < C; ++c) {
      double v = 0;
      for (int j = 0; j < N; ++j) v += m[c][j] * f[j];
      out.data[i * C + c] = float(std::clamp(v, 0.0, 1.0));
    }
  }
}

}  // namespace

Image fit_affine_per_object(const Image& p, const Image& t, const std::vector<int32_t>& ids) {
  if (!p.same_size(t) || p.channels != t.channels || ids.size() != p.pixels())
    throw std::invalid_argument("fit_affine_per_object: shapes differ");
  Image out = p;
  if (p.channels == 3)
    fit<3>(p, t, ids, out);
  else if (p.channels == 1)
    fit<1>(p, t, ids, out);
  else
    throw std::invalid_argument("fit_affine_per_object: 1 or 3 channels expected");
  return out;
}

}  // namespace iif::synth

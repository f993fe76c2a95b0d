// Pose refinement by photometric consistency on the mesh; the algorithm is described in
// pose_refine.h and docs/file-formats.md.
#include "calib/pose_refine.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "core/spd_solve.h"
#include "scene/colmap_camera.h"
#include "render/ray_scene.h"

namespace iif::calib {
namespace {

// ---- small double-precision rigid transforms ---------------------------------------------

struct Rigid {  // x_cam = R x_world + t (world-to-camera)
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> t{0, 0, 0};
  std::array<double, 3> apply(const Vec3f& p) const {
    return {R[0] * p.x + R[1] * p.y + R[2] * p.z + t[0], R[3] * p.x + R[4] * p.y + R[5] * p.z + t[1],
            R[6] * p.x + R[7] * p.y + R[8] * p.z + t[2]};
  }
};

Rigid world_to_camera(const Camera& c) {
  Mat4 w2c = c.c2w.rigid_inverse();
  Rigid r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.R[i * 3 + j] = w2c(i, j);
    r.t[i] = w2c(i, 3);
  }
  return r;
}

Camera with_pose(Camera c, const Rigid& w2c) {
  // c2w = [R^T | -R^T t]
  for (int i = 0; i < 3; ++i) {
    double centre = 0;
    for (int j = 0; j < 3; ++j) {
      c.c2w(i, j) = float(w2c.R[j * 3 + i]);
      centre -= w2c.R[j * 3 + i] * w2c.t[j];
    }
    c.c2w(i, 3) = float(centre);
  }
  return c;
}

// Rodrigues: rotation by the axis-angle vector w.
std::array<double, 9> rotation(const double* w) {
  const double th = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  const double a = th > 1e-12 ? std::sin(th) / th : 1.0;
  const double b = th > 1e-6 ? (1 - std::cos(th)) / (th * th) : 0.5;
  const double K[9] = {0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0};
  std::array<double, 9> R{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double kk = 0;
      for (int k = 0; k < 3; ++k) kk += K[i * 3 + k] * K[k * 3 + j];
      R[i * 3 + j] = (i == j ? 1.0 : 0.0) + a * K[i * 3 + j] + b * kk;
    }
  return R;
}

// exp(xi) * T: the update acts in the camera frame (xi = rotation w, translation v).
Rigid left_update(const Rigid& T, const double* xi) {
  const auto D = rotation(xi);
  Rigid out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += D[i * 3 + k] * T.R[k * 3 + j];
      out.R[i * 3 + j] = s;
    }
    out.t[i] = D[i * 3] * T.t[0] + D[i * 3 + 1] * T.t[1] + D[i * 3 + 2] * T.t[2] + xi[3 + i];
  }
  return out;
}


// ---- images ----------------------------------------------------------------------------

// Grey level of one view at one blur: value and its central-difference gradient (per pixel).
struct GreyLevel {
  int width = 0, height = 0;
  std::vector<float> value, gx, gy;
};

// gamma > 1 (HDR input): luminance^(1/gamma), the compression an LDR camera applies, so that
// emitters and highlights tens of times brighter than the walls do not outweigh them.
std::vector<float> grey_of(const View& v, bool divide_exposure, float gamma) {
  const Image& im = v.image;
  std::vector<float> g(im.pixels());
  const float s = divide_exposure && v.exposure > 0 ? 1.0f / v.exposure : 1.0f;
  const float inv_gamma = 1.0f / gamma;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const float l = s * luminance(rgb_at(im, x, y));
      g[size_t(y) * im.width + x] = gamma == 1.0f ? l : std::pow(std::max(l, 0.0f), inv_gamma);
    }
  return g;
}

// Separable Gaussian blur, edges clamped.
std::vector<float> blur(const std::vector<float>& in, int w, int h, float sigma) {
  if (sigma < 0.3f) return in;
  const int r = int(std::ceil(3 * sigma));
  std::vector<float> k(size_t(2 * r + 1));
  float sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[size_t(i + r)] = std::exp(-0.5f * float(i * i) / (sigma * sigma));
  for (float& v : k) v /= sum;
  std::vector<float> tmp(in.size()), out(in.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float s = 0;
      for (int i = -r; i <= r; ++i) s += k[size_t(i + r)] * in[size_t(y) * w + std::clamp(x + i, 0, w - 1)];
      tmp[size_t(y) * w + x] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float s = 0;
      for (int i = -r; i <= r; ++i) s += k[size_t(i + r)] * tmp[size_t(std::clamp(y + i, 0, h - 1)) * w + x];
      out[size_t(y) * w + x] = s;
    }
  return out;
}

GreyLevel make_level(const std::vector<float>& grey, int w, int h, float sigma) {
  GreyLevel L;
  L.width = w;
  L.height = h;
  L.value = blur(grey, w, h, sigma);
  L.gx.assign(L.value.size(), 0.0f);
  L.gy.assign(L.value.size(), 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      L.gx[i] = 0.5f * (L.value[size_t(y) * w + std::min(x + 1, w - 1)] - L.value[size_t(y) * w + std::max(x - 1, 0)]);
      L.gy[i] = 0.5f * (L.value[size_t(std::min(y + 1, h - 1)) * w + x] - L.value[size_t(std::max(y - 1, 0)) * w + x]);
    }
  return L;
}

struct Sample {
  float value, gx, gy;
};

// Bilinear sample at image position (u, v) (pixel centres at +0.5); false outside the image.
bool sample(const GreyLevel& L, double u, double v, Sample& s) {
  const double x = u - 0.5, y = v - 0.5;
  if (!(x >= 0 && y >= 0 && x < L.width - 1 && y < L.height - 1)) return false;
  const int x0 = int(x), y0 = int(y);
  const float fx = float(x - x0), fy = float(y - y0);
  const size_t i = size_t(y0) * L.width + x0;
  const size_t w = size_t(L.width);
  auto lerp = [&](const std::vector<float>& a) {
    return (1 - fy) * ((1 - fx) * a[i] + fx * a[i + 1]) + fy * ((1 - fx) * a[i + w] + fx * a[i + w + 1]);
  };
  s = {lerp(L.value), lerp(L.gx), lerp(L.gy)};
  return true;
}

// ---- surface points and visibility -------------------------------------------------------

struct SurfacePoint {
  Vec3f p, n;
};

std::vector<SurfacePoint> sample_surface(const RayScene& rs, int count, uint64_t seed) {
  const Mesh& m = rs.mesh();
  std::vector<double> cdf(m.triangles.size());
  double total = 0;
  for (size_t t = 0; t < m.triangles.size(); ++t) cdf[t] = total += triangle_area(m, t);
  std::vector<SurfacePoint> pts;
  if (total <= 0) return pts;
  Pcg32 rng(seed, 0x5eed);
  pts.reserve(size_t(count));
  for (int i = 0; i < count; ++i) {
    const double a = double(rng.uniform()) * total;
    const size_t t = std::min(size_t(std::upper_bound(cdf.begin(), cdf.end(), a) - cdf.begin()), cdf.size() - 1);
    const float u1 = rng.uniform(), u2 = rng.uniform();
    pts.push_back({triangle_point(m, t, u1, u2), rs.triangle_normal(uint32_t(t))});
  }
  return pts;
}

// Points of `pts` that `cam` sees cleanly: inside the image by `ring` pixels, not grazing, and
// the point's tangent plane agrees with the depth map at its pixel and on rings around it.
std::vector<int> visible_points(const RayScene& rs, const Camera& cam, const std::vector<SurfacePoint>& pts, int ring,
                                const PoseRefineOptions& o) {
  const int W = cam.width, H = cam.height;
  std::vector<float> depth(size_t(W) * H);
  std::vector<Ray> rays(static_cast<size_t>(W));
  std::vector<Hit> hits(static_cast<size_t>(W));
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) rays[size_t(x)] = cam.ray(x + 0.5f, y + 0.5f);
    rs.intersect_many(rays.data(), hits.data(), rays.size());
    for (int x = 0; x < W; ++x) depth[size_t(y) * W + x] = hits[size_t(x)].valid ? hits[size_t(x)].t : -1.0f;
  }
  std::vector<std::array<int, 2>> offsets{{0, 0}};
  if (ring > 0) for (int r : {std::max(1, ring / 2), ring}) {
    const int d = std::max(1, int(std::lround(0.7071 * r)));
    for (std::array<int, 2> off : {std::array<int, 2>{r, 0}, {-r, 0}, {0, r}, {0, -r}, {d, d}, {-d, d}, {d, -d}, {-d, -d}})
      offsets.push_back(off);
    if (ring == 1) break;
  }
  const Vec3f o_c = cam.c2w.translation();
  std::vector<int> seen;
  for (size_t i = 0; i < pts.size(); ++i) {
    const SurfacePoint& sp = pts[i];
    Vec2f uv;
    if (!cam.project(sp.p, uv)) continue;
    const int px = int(std::floor(uv.x)), py = int(std::floor(uv.y));
    if (px < ring + 2 || py < ring + 2 || px >= W - ring - 2 || py >= H - ring - 2) continue;
    const Vec3f to = sp.p - o_c;
    const float dist = length(to);
    if (std::abs(dot(to, sp.n)) < o.min_cos * dist) continue;
    const float plane = dot(to, sp.n);  // plane: dot(x - o, n) = plane
    bool ok = true;
    for (const auto& off : offsets) {
      const int qx = px + off[0], qy = py + off[1];
      const float t_hit = depth[size_t(qy) * W + qx];
      const Vec3f d = cam.ray(qx + 0.5f, qy + 0.5f).dir;
      const float dn = dot(d, sp.n);
      if (t_hit < 0 || std::abs(dn) < 1e-4f) {
        ok = false;
        break;
      }
      const float t_plane = plane / dn;
      if (!(t_plane > 0) || std::abs(t_hit - t_plane) > o.depth_tolerance * t_plane) {
        ok = false;
        break;
      }
    }
    if (ok) seen.push_back(int(i));
  }
  return seen;
}

// ---- the consistency problem: visibility, gains, and who sees which point ---------------------

struct Problem {
  std::vector<std::vector<int>> seen;       // per view: points it sees that another view sees too
  std::vector<float> gain;                  // per view grey-level gain, fixed while poses move
  std::vector<size_t> start;                // per used point: its observations obs[start[i], start[i+1])
  std::vector<std::array<int, 2>> obs;      // (view, index into seen[view])
};

Problem build_problem(const RayScene& rs, const std::vector<Camera>& cams, const std::vector<GreyLevel>& levels,
                      const std::vector<SurfacePoint>& pts, int ring, const PoseRefineOptions& o) {
  const size_t V = cams.size();
  std::vector<std::vector<int>> seen(V);
  std::vector<std::vector<float>> val(V);
  tbb::parallel_for(size_t(0), V, [&](size_t v) {
    FtzDazScope ftz;
    std::vector<int> vis = visible_points(rs, cams[v], pts, ring, o);
    const Rigid T = world_to_camera(cams[v]);
    const Camera& c = cams[v];
    for (int i : vis) {
      const auto q = T.apply(pts[size_t(i)].p);
      Sample s;
      if (q[2] <= 1e-9 || !sample(levels[v], c.fx * q[0] / q[2] + c.cx, c.fy * q[1] / q[2] + c.cy, s)) continue;
      seen[v].push_back(i);
      val[v].push_back(s.value);
    }
  });
  // Serial over views in order from here on: the result does not depend on the threads.
  std::vector<int> count(pts.size(), 0);
  for (size_t v = 0; v < V; ++v)
    for (int i : seen[v]) ++count[size_t(i)];
  std::vector<float> gain(V, 1.0f);
  if (o.gains) {
    std::vector<double> sum(pts.size());
    for (int round = 0; round < 4; ++round) {
      std::fill(sum.begin(), sum.end(), 0.0);
      for (size_t v = 0; v < V; ++v)
        for (size_t k = 0; k < seen[v].size(); ++k) sum[size_t(seen[v][k])] += double(gain[v]) * val[v][k];
      // g_v = argmin sum (g s - mean)^2, then geometric mean 1 (the gains' overall scale is free).
      double log_sum = 0;
      int n_log = 0;
      for (size_t v = 0; v < V; ++v) {
        double sc = 0, ss = 0;
        for (size_t k = 0; k < seen[v].size(); ++k) {
          const size_t i = size_t(seen[v][k]);
          if (count[i] < 2) continue;
          sc += double(val[v][k]) * (sum[i] / count[i]);
          ss += double(val[v][k]) * val[v][k];
        }
        if (ss > 0 && sc > 0) {
          gain[v] = float(sc / ss);
          log_sum += std::log(gain[v]);
          ++n_log;
        }
      }
      const float norm = n_log ? float(std::exp(-log_sum / n_log)) : 1.0f;
      for (float& g : gain) g *= norm;
    }
  }
  Problem P;
  P.gain = gain;
  P.seen.resize(V);
  std::vector<std::vector<std::array<int, 2>>> of_point(pts.size());
  for (size_t v = 0; v < V; ++v)
    for (int i : seen[v])
      if (count[size_t(i)] >= 2) {
        of_point[size_t(i)].push_back({int(v), int(P.seen[v].size())});
        P.seen[v].push_back(i);
      }
  P.start.push_back(0);
  for (const auto& list : of_point) {
    if (list.size() < 2) continue;
    P.obs.insert(P.obs.end(), list.begin(), list.end());
    P.start.push_back(P.obs.size());
  }
  return P;
}

// ---- joint Levenberg-Marquardt over all poses ---------------------------------------------

// The intrinsics shared by all views that the refinement may move: a focal-length scale and a
// residual radial distortion k of the given images (a point at pinhole normalised coordinates
// (x, y) shows at (x, y) (1 + k r^2), r^2 = x^2 + y^2; COLMAP's SIMPLE_RADIAL convention).
struct SharedIntrinsics {
  double focal_scale = 1.0;
  double radial_k = 0.0;
};

// Each view's gained grey value at its points and its derivative by the view's se(3) update.
struct ViewSamples {
  std::vector<float> value;
  std::vector<std::array<float, 8>> jac;  // by the se(3) update, then by log focal scale and by k
  std::vector<uint8_t> inside;
};

std::vector<ViewSamples> sample_views(const std::vector<Camera>& cams, const std::vector<Rigid>& T,
                                      const std::vector<GreyLevel>& L, const std::vector<SurfacePoint>& pts,
                                      const Problem& P, bool jacobian, SharedIntrinsics in = {}) {
  std::vector<ViewSamples> out(T.size());
  const double k = in.radial_k;
  tbb::parallel_for(size_t(0), T.size(), [&](size_t v) {
    Camera c = cams[v];
    c.fx = float(c.fx * in.focal_scale);
    c.fy = float(c.fy * in.focal_scale);
    const double g = P.gain[v];
    ViewSamples& vs = out[v];
    const size_t n = P.seen[v].size();
    vs.value.assign(n, 0.0f);
    vs.inside.assign(n, 0);
    if (jacobian) vs.jac.assign(n, {});
    for (size_t i = 0; i < n; ++i) {
      const auto q = T[v].apply(pts[size_t(P.seen[v][i])].p);
      if (q[2] <= 1e-9) continue;
      const double iz = 1.0 / q[2], x = q[0] * iz, y = q[1] * iz, r2 = x * x + y * y, d = 1 + k * r2;
      Sample s;
      if (!sample(L[v], float(c.fx * x * d + c.cx), float(c.fy * y * d + c.cy), s)) continue;
      vs.inside[i] = 1;
      vs.value[i] = float(g * s.value);
      if (!jacobian) continue;
      const double a = g * s.gx * c.fx, b = g * s.gy * c.fy;  // d value / d (pixel x, y), times f
      // d value / d (x, y) through the distortion: d(x d)/dx = d + 2k x^2, d(x d)/dy = 2k x y.
      const double dx = a * (d + 2 * k * x * x) + b * 2 * k * x * y;
      const double dy = a * 2 * k * x * y + b * (d + 2 * k * y * y);
      const double gq[3] = {dx * iz, dy * iz, -(dx * x + dy * y) * iz};  // d value / d q
      // q' = q + w x q + v: d value / dw = q x gq, d value / dv = gq.
      vs.jac[i] = {float(q[1] * gq[2] - q[2] * gq[1]), float(q[2] * gq[0] - q[0] * gq[2]),
                   float(q[0] * gq[1] - q[1] * gq[0]), float(gq[0]), float(gq[1]), float(gq[2]),
                   float((a * x + b * y) * d),    // d value / d log f
                   float((a * x + b * y) * r2)};  // d value / d k
    }
  });
  return out;
}

double huber(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? 0.5 * r * r : delta * (a - 0.5 * delta);
}

// Calls f(view, index, residual, n) for every observation of a point seen inside >= 2 images;
// the residual is the gained value minus the mean of the point's values. Returns the number of
// observations that fell out (their point lost a view, or kept fewer than two).
template <class F>
size_t for_each_residual(const Problem& P, const std::vector<ViewSamples>& S, F&& f) {
  size_t lost = 0;
  for (size_t i = 0; i + 1 < P.start.size(); ++i) {
    double sum = 0;
    int n = 0;
    for (size_t j = P.start[i]; j < P.start[i + 1]; ++j) {
      const auto [v, k] = P.obs[j];
      if (S[size_t(v)].inside[size_t(k)]) {
        sum += S[size_t(v)].value[size_t(k)];
        ++n;
      }
    }
    const size_t total = P.start[i + 1] - P.start[i];
    if (n < 2) {
      lost += total;
      continue;
    }
    lost += total - size_t(n);
    const double mean = sum / n;
    for (size_t j = P.start[i]; j < P.start[i + 1]; ++j) {
      const auto [v, k] = P.obs[j];
      if (S[size_t(v)].inside[size_t(k)]) f(j, double(S[size_t(v)].value[size_t(k)]) - mean, n);
    }
  }
  return lost;
}

// Robust cost; an observation that leaves the image costs as an outlier at 2 delta, so that
// leaving is not a way down.
double cost_of(const Problem& P, const std::vector<ViewSamples>& S, double delta) {
  double c = 0;
  const size_t lost = for_each_residual(P, S, [&](size_t, double r, int) { c += huber(r, delta); });
  return c + double(lost) * huber(2 * delta, delta);
}

// A few LM steps on all poses at once: sum over points p and their views v of
// huber(g_v I_v(T_v p) - mean_u g_u I_u(T_u p)), by IRLS. With e = (1 - 11^T/n) y and weights
// w, the Gauss-Newton blocks are H_uw = (w_u [u=w] - (w_u + w_w)/n + W/n^2) J_u^T J_w and the
// gradient g_u = (w_u e_u - sum_v w_v e_v / n) J_u. Views in `frozen` keep their pose.
// `radial_k` is the residual distortion so far (it stays in the images); the returned focal
// scale applies to `cams`, the returned k replaces radial_k.
SharedIntrinsics refine_jointly(const std::vector<Camera>& cams, std::vector<Rigid>& T, const std::vector<GreyLevel>& L,
                                const std::vector<SurfacePoint>& pts, const Problem& P, const std::vector<bool>& frozen,
                                double radial_k, const PoseRefineOptions& o) {
  // Unknowns: 6 per view, then the log of a focal-length scale and the radial k shared by all
  // views (frozen unless refine_focal / refine_radial).
  constexpr size_t kShared = 2;
  const size_t V = T.size(), n = 6 * V + kShared, first_shared = 6 * V;
  SharedIntrinsics in{1.0, radial_k};
  std::vector<ViewSamples> S = sample_views(cams, T, L, pts, P, true, in);
  double delta;
  {
    std::vector<float> a;
    for_each_residual(P, S, [&](size_t, double r, int) { a.push_back(float(std::abs(r))); });
    if (a.empty()) return in;
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    delta = std::max(1e-6, double(o.huber_k) * 1.4826 * a[a.size() / 2]);
  }
  double cost = cost_of(P, S, delta);
  double lambda = 1e-3;
  std::vector<double> H(n * n), grad(n);
  // Row of unknown r (0-5 the view's se(3), 6 log focal, 7 k) of a view's Jacobian.
  auto index = [&](size_t view, int r) { return r < 6 ? 6 * view + size_t(r) : first_shared + size_t(r - 6); };
  bool rebuild = true;
  for (int it = 0; it < o.inner_iterations; ++it) {
    if (rebuild) {
      std::fill(H.begin(), H.end(), 0.0);
      std::fill(grad.begin(), grad.end(), 0.0);
      for (size_t i = 0; i + 1 < P.start.size(); ++i) {
        // The point's inside observations, their residuals and IRLS weights.
        std::array<int, 64> vv;
        std::array<const std::array<float, 8>*, 64> jj;
        std::array<double, 64> ww, ee;
        int m = 0;
        double sum = 0;
        for (size_t j = P.start[i]; j < P.start[i + 1] && m < 64; ++j) {
          const auto [v, k] = P.obs[j];
          if (!S[size_t(v)].inside[size_t(k)]) continue;
          vv[size_t(m)] = v;
          jj[size_t(m)] = &S[size_t(v)].jac[size_t(k)];
          ee[size_t(m)] = S[size_t(v)].value[size_t(k)];
          sum += ee[size_t(m)];
          ++m;
        }
        if (m < 2) continue;
        const double mean = sum / m, inv = 1.0 / m;
        double W = 0, we = 0;
        for (int a = 0; a < m; ++a) {
          ee[size_t(a)] -= mean;
          const double r = std::abs(ee[size_t(a)]);
          ww[size_t(a)] = r <= delta ? 1.0 : delta / r;
          W += ww[size_t(a)];
          we += ww[size_t(a)] * ee[size_t(a)];
        }
        for (int a = 0; a < m; ++a) {
          const size_t u = size_t(vv[size_t(a)]);
          const auto& Ju = *jj[size_t(a)];
          const double gu = ww[size_t(a)] * ee[size_t(a)] - we * inv;
          for (int r = 0; r < 8; ++r) grad[index(u, r)] += gu * Ju[size_t(r)];
          for (int b = 0; b < m; ++b) {
            const size_t w = size_t(vv[size_t(b)]);
            const double c = (a == b ? ww[size_t(a)] : 0.0) - (ww[size_t(a)] + ww[size_t(b)]) * inv + W * inv * inv;
            const auto& Jw = *jj[size_t(b)];
            for (int r = 0; r < 8; ++r) {
              const double cr = c * Ju[size_t(r)];
              double* row = &H[index(u, r) * n];
              for (int s2 = 0; s2 < 8; ++s2) row[index(w, s2)] += cr * Jw[size_t(s2)];
            }
          }
        }
      }
      auto freeze = [&](size_t r) {
        for (size_t c = 0; c < n; ++c) H[r * n + c] = H[c * n + r] = 0.0;
        H[r * n + r] = 1.0;
        grad[r] = 0.0;
      };
      for (size_t v = 0; v < V; ++v)
        if (frozen[v])
          for (size_t r = 6 * v; r < 6 * v + 6; ++r) freeze(r);
      if (!o.refine_focal) freeze(first_shared);
      if (!o.refine_radial) freeze(first_shared + 1);
      rebuild = false;
    }
    std::vector<double> A = H, x(n);
    for (size_t d = 0; d < n; ++d) {
      A[d * n + d] += lambda * H[d * n + d] + 1e-12;
      x[d] = -grad[d];
    }
    if (!solve_spd(A, x, n)) {
      lambda *= 10;
      continue;
    }
    std::vector<Rigid> trial(V);
    for (size_t v = 0; v < V; ++v) trial[v] = left_update(T[v], &x[6 * v]);
    // Steps of the shared intrinsics are bounded: 5 % of focal length, 0.02 of k (~1.5 px at the
    // corners of a 70 degree view) per step.
    const SharedIntrinsics trial_in{in.focal_scale * std::exp(std::clamp(x[first_shared], -0.05, 0.05)),
                                    in.radial_k + std::clamp(x[first_shared + 1], -0.02, 0.02)};
    std::vector<ViewSamples> St = sample_views(cams, trial, L, pts, P, true, trial_in);
    const double c = cost_of(P, St, delta);
    if (c < cost) {
      T = std::move(trial);
      in = trial_in;
      S = std::move(St);
      cost = c;
      lambda = std::max(1e-7, lambda / 3);
      rebuild = true;
    } else {
      lambda *= 8;
    }
  }
  return in;
}

// ---- the common motion of all views --------------------------------------------------------

// Eigenvector of the largest eigenvalue of a symmetric 4x4 matrix (cyclic Jacobi).
std::array<double, 4> top_eigenvector4(std::array<double, 16> A) {
  std::array<double, 16> V{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = 0;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) off += A[p * 4 + q] * A[p * 4 + q];
    if (off < 1e-30) break;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) {
        const double apq = A[p * 4 + q];
        if (std::abs(apq) < 1e-300) continue;
        const double theta = (A[q * 4 + q] - A[p * 4 + p]) / (2 * apq);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {  // A <- J^T A J
          const double akp = A[k * 4 + p], akq = A[k * 4 + q];
          A[k * 4 + p] = c * akp - s * akq;
          A[k * 4 + q] = s * akp + c * akq;
        }
        for (int k = 0; k < 4; ++k) {
          const double apk = A[p * 4 + k], aqk = A[q * 4 + k];
          A[p * 4 + k] = c * apk - s * aqk;
          A[q * 4 + k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 4; ++k) {
          const double vkp = V[k * 4 + p], vkq = V[k * 4 + q];
          V[k * 4 + p] = c * vkp - s * vkq;
          V[k * 4 + q] = s * vkp + c * vkq;
        }
      }
  }
  int best = 0;
  for (int i = 1; i < 4; ++i)
    if (A[i * 4 + i] > A[best * 4 + best]) best = i;
  return {V[best], V[4 + best], V[8 + best], V[12 + best]};
}

// Moves all of `cams` by the one world rigid motion that best puts them back on `reference`
// (least squares over each camera's centre and the tips of its axes, `arm` long; Horn's
// quaternion method): the common motion of all views is taken out, their relative motion kept.
void remove_common_motion(std::vector<Camera>& cams, const std::vector<Camera>& reference, float arm) {
  std::vector<Vec3f> a, b;  // a: current, b: reference
  for (size_t v = 0; v < cams.size(); ++v)
    for (int k = -1; k < 3; ++k) {
      auto tip = [&](const Camera& c) {
        Vec3f p = c.c2w.translation();
        if (k >= 0) p += Vec3f(c.c2w(0, k), c.c2w(1, k), c.c2w(2, k)) * arm;
        return p;
      };
      a.push_back(tip(cams[v]));
      b.push_back(tip(reference[v]));
    }
  double ca[3] = {0, 0, 0}, cb[3] = {0, 0, 0};
  for (size_t i = 0; i < a.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      ca[d] += a[i][d] / double(a.size());
      cb[d] += b[i][d] / double(b.size());
    }
  double S[9] = {};  // sum (a - ca)(b - cb)^T
  for (size_t i = 0; i < a.size(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) S[r * 3 + c] += (a[i][r] - ca[r]) * (b[i][c] - cb[c]);
  const double xx = S[0], xy = S[1], xz = S[2], yx = S[3], yy = S[4], yz = S[5], zx = S[6], zy = S[7], zz = S[8];
  const std::array<double, 16> N{xx + yy + zz, yz - zy,      zx - xz,       xy - yx,       yz - zy, xx - yy - zz,
                                 xy + yx,      zx + xz,      zx - xz,       xy + yx,       yy - xx - zz, yz + zy,
                                 xy - yx,      zx + xz,      yz + zy,       zz - xx - yy};
  const auto q = top_eigenvector4(N);  // (w, x, y, z): rotation taking a to b
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double R[9] = {w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),
                       2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),
                       2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z};
  double t[3];
  for (int r = 0; r < 3; ++r) t[r] = cb[r] - (R[r * 3] * ca[0] + R[r * 3 + 1] * ca[1] + R[r * 3 + 2] * ca[2]);
  for (Camera& c : cams) {
    const Mat4 old = c.c2w;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 4; ++col) {
        double s = col == 3 ? t[r] : 0.0;
        for (int k = 0; k < 3; ++k) s += R[r * 3 + k] * old(k, col);
        c.c2w(r, col) = float(s);
      }
  }
}

}  // namespace

void remove_radial_distortion(View& view, double radial_k) {
  // The loader's undistortion (scene/colmap_camera.h) with an OPENCV camera whose only term is k1.
  const Camera& c = view.camera;
  scene::ColmapCamera cam;
  cam.model = scene::ColmapModelId::OpenCV;
  cam.width = uint64_t(c.width);
  cam.height = uint64_t(c.height);
  cam.params = {c.fx, c.fy, c.cx, c.cy, radial_k, 0, 0, 0};
  size_t outside = 0;
  auto resample = [&](Image& im) {
    if (!im.empty()) im = scene::undistort_image(im, cam, outside);
  };
  resample(view.image);
  resample(view.truth.albedo);
  resample(view.truth.roughness);
  resample(view.truth.metallic);
  resample(view.truth.emission);
  if (!view.object_index.empty()) view.object_index = scene::undistort_ids(view.object_index, cam);
}

float rotation_difference_deg(const Mat4& a, const Mat4& b) {
  double R[9];  // R_a R_b^T; the angle from atan2(|axis|, cos), exact also for small angles
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      R[i * 3 + j] = 0;
      for (int k = 0; k < 3; ++k) R[i * 3 + j] += double(a(i, k)) * b(j, k);
    }
  const double c = 0.5 * (R[0] + R[4] + R[8] - 1);
  const double x = R[7] - R[5], y = R[2] - R[6], z = R[3] - R[1];
  return float(std::atan2(0.5 * std::sqrt(x * x + y * y + z * z), c) * 180.0 / 3.14159265358979323846);
}

std::shared_ptr<Scene> scene_with_cameras(const Scene& scene, const std::vector<Camera>& cameras, double radial_k) {
  if (cameras.size() != scene.views.size()) throw std::invalid_argument("scene_with_cameras: one camera per view");
  auto out = std::make_shared<Scene>();
  out->root = scene.root;
  out->mesh = scene.mesh;
  out->views = scene.views;
  out->ldr = scene.ldr;
  out->truth_crf = scene.truth_crf;
  for (size_t v = 0; v < cameras.size(); ++v) out->views[v].camera = cameras[v];
  if (radial_k != 0)
    tbb::parallel_for(size_t(0), out->views.size(), [&](size_t v) { remove_radial_distortion(out->views[v], radial_k); });
  return out;
}

PoseRefineResult refine_poses(const Scene& scene, const PoseRefineOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (scene.views.empty()) throw std::invalid_argument("refine_poses: the scene has no views");
  check_ray_mesh(scene.mesh, "refine_poses");
  for (const View& v : scene.views)
    if (v.image.empty() || v.image.width != v.camera.width || v.image.height != v.camera.height)
      throw std::invalid_argument("refine_poses: view '" + v.name + "' has no image of its camera's size");
  FtzDazScope ftz;
  const RayScene rs(scene.mesh);
  const std::vector<SurfacePoint> pts = sample_surface(rs, o.points, o.seed);
  const size_t V = scene.views.size();
  std::vector<std::vector<float>> grey(V);
  tbb::parallel_for(size_t(0), V, [&](size_t v) {
    grey[v] = grey_of(scene.views[v], !scene.ldr && !o.gains, scene.ldr ? 1.0f : o.hdr_gamma);
  });

  std::vector<Camera> initial(V), cams(V);
  for (size_t v = 0; v < V; ++v) initial[v] = cams[v] = scene.views[v].camera;
  auto levels_at = [&](float sigma) {
    std::vector<GreyLevel> L(V);
    tbb::parallel_for(size_t(0), V, [&](size_t v) {
      L[v] = make_level(grey[v], scene.views[v].camera.width, scene.views[v].camera.height, sigma);
    });
    return L;
  };
  auto ring_of = [&](float sigma) { return o.exclude_edges ? int(std::ceil(2 * sigma)) + 1 : 0; };
  const float finest = o.coarsest_blur / float(1 << std::max(0, o.levels - 1));

  // Residual per view at the finest level: RMS and points, for the report.
  auto measure = [&](const std::vector<GreyLevel>& L, const std::vector<Camera>& at, double radial_k,
                     std::vector<float>& rms, std::vector<int>& used) {
    const Problem P = build_problem(rs, at, L, pts, ring_of(finest), o);
    std::vector<Rigid> T(V);
    for (size_t v = 0; v < V; ++v) T[v] = world_to_camera(at[v]);
    const std::vector<ViewSamples> S = sample_views(at, T, L, pts, P, false, {1.0, radial_k});
    std::vector<double> sq(V, 0.0);
    used.assign(V, 0);
    for_each_residual(P, S, [&](size_t j, double r, int) {
      const size_t v = size_t(P.obs[j][0]);
      sq[v] += r * r;
      ++used[v];
    });
    rms.assign(V, 0);
    for (size_t v = 0; v < V; ++v) rms[v] = used[v] ? float(std::sqrt(sq[v] / used[v])) : 0.0f;
  };

  const float arm = 0.25f * length(rs.bounds_max() - rs.bounds_min());  // weighs rotation against translation
  PoseRefineResult res;
  res.surface_points = int(pts.size());
  res.views.resize(V);
  std::vector<float> rms;
  std::vector<int> used;
  {
    const auto L = levels_at(finest);
    measure(L, cams, 0.0, rms, used);
    for (size_t v = 0; v < V; ++v) {
      res.views[v].name = scene.views[v].name;
      res.views[v].residual_before = rms[v];
      res.views[v].points_before = used[v];
    }
  }

  // Visibility (build_problem) stays pinhole: a residual distortion of a few pixels at the
  // corners only moves which points the depth-edge test leaves out.
  double radial_k = 0;
  std::vector<GreyLevel> L;  // the current level; after the loop the finest, for the final residuals
  for (int level = 0; level < o.levels; ++level) {
    const float sigma = o.coarsest_blur / float(1 << level);
    L = levels_at(sigma);
    for (int outer = 0; outer < o.outer_iterations; ++outer) {
      const Problem P = build_problem(rs, cams, L, pts, ring_of(sigma), o);
      std::vector<bool> frozen(V);
      std::vector<Rigid> T(V);
      for (size_t v = 0; v < V; ++v) {
        frozen[v] = int(P.seen[v].size()) < o.min_points;
        T[v] = world_to_camera(cams[v]);
      }
      const SharedIntrinsics in = refine_jointly(cams, T, L, pts, P, frozen, radial_k, o);
      radial_k = in.radial_k;
      for (size_t v = 0; v < V; ++v) {
        cams[v] = with_pose(cams[v], T[v]);
        cams[v].fx = float(cams[v].fx * in.focal_scale);
        cams[v].fy = float(cams[v].fy * in.focal_scale);
      }
      // On the blurred levels the common motion is biased (a blur covers different surface areas in
      // different views), so only the finest level may move it.
      if (level + 1 < o.levels) remove_common_motion(cams, initial, arm);
    }
  }

  // An update beyond the plausible range means the view locked onto something else: keep it.
  for (size_t v = 0; v < V; ++v) {
    ViewPoseReport& r = res.views[v];
    r.rotation_deg = rotation_difference_deg(cams[v].c2w, initial[v].c2w);
    r.translation = length(cams[v].c2w.translation() - initial[v].c2w.translation());
    if (r.rotation_deg > o.max_rotation_deg || r.translation > o.max_translation) {
      r.kept = true;
      r.rejected_rotation_deg = r.rotation_deg;
      r.rejected_translation = r.translation;
      cams[v].c2w = initial[v].c2w;  // (a refined focal length stays)
    }
  }
  {
    if (o.levels <= 0) L = levels_at(finest);
    measure(L, cams, radial_k, rms, used);
    for (size_t v = 0; v < V; ++v) {
      res.views[v].residual_after = rms[v];
      res.views[v].points_after = used[v];
      if (res.views[v].kept) res.views[v].rotation_deg = res.views[v].translation = 0;
    }
  }
  res.focal_scale = initial[0].fx > 0 ? double(cams[0].fx) / initial[0].fx : 1.0;
  res.radial_k = radial_k;
  res.cameras = std::move(cams);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace iif::calib

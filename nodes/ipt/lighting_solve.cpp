#include "ipt/lighting_solve.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/rng.h"
#include "ipt/nnls.h"
#include "ipt/unseen_reflection.h"

namespace iif::ipt {

Vec3f TransportMatrix::radiance(size_t p, const std::vector<Vec3f>& le) const {
  Vec3f L = indirect[p];
  for (uint64_t k = row_ptr[p]; k < row_ptr[p + 1]; ++k) L += val[k] * le[col[k]];
  return L;
}

namespace {

// Active-set passes of the linear solve over the clamped LDR pixels and re-weighting.
constexpr int kClampPasses = 12;

void add_entry(std::vector<std::pair<uint32_t, Vec3f>>& row, uint32_t e, const Vec3f& v) {
  for (auto& [c, x] : row)
    if (c == e) {
      x += v;
      return;
    }
  row.emplace_back(e, v);
}

// The shading normal of a hit, turned toward the ray that arrived along `dir`.
Vec3f facing(const Vec3f& ng, const Vec3f& dir) { return dot(ng, dir) < 0 ? ng : -ng; }

}  // namespace

TransportMatrix build_transport(const RayScene& rays, const EmitterGeometry& em, const SurfaceLightField& slf,
                                const std::vector<ShadingPoint>& points, int spp, uint64_t seed,
                                const EmitterReflection* reflection, const MaterialField* unseen_materials) {
  const size_t n = points.size();
  const bool reflects = reflection && !reflection->empty();
  // Emitter e reached on `side` with path weight v: its Le, plus what it reflects.
  auto add_emitter = [&](std::vector<std::pair<uint32_t, Vec3f>>& row, Vec3f& ind, int e, int side, const Vec3f& v) {
    add_entry(row, uint32_t(e), v);
    if (!reflects) return;
    ind += v * reflection->slf[size_t(side)][size_t(e)];
    for (const auto& [f, w] : reflection->from_emitters[size_t(side)][size_t(e)]) add_entry(row, f, v * w);
  };
  std::vector<std::vector<std::pair<uint32_t, Vec3f>>> rows(n);
  std::vector<Vec3f> indirect(n, Vec3f(0));
  std::vector<uint8_t> sees_emitter(n, 0);
  const float eps = rays.scene_epsilon();
  std::atomic<size_t> indirect_rays{0}, unseen_rays{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t>& range) {
    enable_ftz_daz();
    size_t range_rays = 0, range_unseen = 0;
    UnseenHits unseen;
    for (size_t p = range.begin(); p < range.end(); ++p) {
      unseen.clear();
      const ShadingPoint& sp = points[p];
      auto& row = rows[p];
      int own = sp.prim >= 0 ? em.of_prim(uint32_t(sp.prim)) : -1;
      if (own >= 0) {
        sees_emitter[p] = 1;
        Vec3f ind(0);
        add_emitter(row, ind, own, dot(rays.triangle_normal(uint32_t(sp.prim)), sp.wo) >= 0 ? 0 : 1, Vec3f(1));
        indirect[p] = ind;
        std::sort(row.begin(), row.end(), [](auto& a, auto& b) { return a.first < b.first; });
        continue;
      }
      if (sp.reading_weight > 0) continue;  // a bracket's reading of what is no emitter here: left out
      Pcg32 rng(seed, p);
      const Vec3f origin = sp.position + sp.normal * eps;
      Vec3f ind(0);
      const float inv = 1.0f / float(spp);
      for (int s = 0; s < spp; ++s) {
        // Next-event estimation.
        if (!em.empty()) {
          float us = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
          LightSample ls = em.sample(us, u1, u2);
          Vec3f d = ls.point - origin;
          float dist = length(d);
          if (dist > 0 && ls.pdf_area > 0) {
            Vec3f wi = d / dist;
            float cos_s = dot(sp.normal, wi);
            float pdf_l = em.pdf_solid_angle(ls.emitter, origin, ls.point, ls.normal);
            if (cos_s > 0 && pdf_l > 0 && !rays.occluded(origin, wi, dist * (1 - 1e-4f) - eps)) {
              Vec3f f = brdf_eval(sp.brdf, sp.normal, sp.wo, wi);
              float pdf_b = brdf_pdf(sp.brdf, sp.normal, sp.wo, wi);
              float w = power_heuristic(pdf_l, pdf_b);
              add_emitter(row, ind, ls.emitter, emitter_side(ls.normal, ls.point, origin), f * (cos_s * w / pdf_l * inv));
            }
          }
        }
        // BRDF sampling.
        float u1 = rng.uniform(), u2 = rng.uniform(), ul = rng.uniform();
        BrdfSample bs;
        if (!brdf_sample(sp.brdf, sp.normal, sp.wo, u1, u2, ul, bs) || !(bs.pdf > 0)) continue;
        Hit h = rays.intersect(Ray{origin, bs.wi});
        if (!h.valid) continue;
        Vec3f y = origin + bs.wi * h.t;
        int e = em.of_prim(h.prim);
        if (e >= 0) {
          float pdf_l = em.pdf_solid_angle(e, origin, y, h.ng);
          float w = power_heuristic(bs.pdf, pdf_l);
          add_emitter(row, ind, e, emitter_side(h.ng, y, origin), bs.weight * (w * inv));
        } else {
          bool seen;
          const Vec3f v = slf.lookup(y, seen);
          ++range_rays;
          range_unseen += !seen;
          if (seen || !unseen_materials) ind += bs.weight * v * inv;
          else unseen.add(rays.hit_position(h), facing(h.ng, bs.wi), h.prim, rays.mesh(),
                          bs.weight * inv);
        }
      }
      if (!unseen.empty()) {
        unseen.query(*unseen_materials);
        for (size_t u = 0; u < unseen.size(); ++u)
          reflect_unseen(rays, em, slf, unseen, u, eps, rng,
                         [&](int e, int side, const Vec3f& v) { add_emitter(row, ind, e, side, v); }, ind);
      }
      indirect[p] = ind;
      std::sort(row.begin(), row.end(), [](auto& a, auto& b) { return a.first < b.first; });
    }
    indirect_rays += range_rays;
    unseen_rays += range_unseen;
  });
  TransportMatrix T;
  T.emitters = em.size();
  const Mesh& mesh = rays.mesh();
  for (size_t e = 0; e < em.size(); ++e) {
    const uint32_t tri = em.triangle(int(e));
    T.emitter_object.push_back(tri < mesh.object_id.size() ? mesh.object_id[tri] : -1);
  }
  T.indirect = std::move(indirect);
  T.sees_emitter = std::move(sees_emitter);
  T.indirect_rays = indirect_rays;
  T.indirect_unseen_rays = unseen_rays;
  T.unseen_modelled = unseen_materials != nullptr;
  for (size_t p = 0; p < n; ++p) {
    for (auto& [c, v] : rows[p]) {
      T.col.push_back(c);
      T.val.push_back(v);
    }
    T.row_ptr.push_back(T.col.size());
  }
  return T;
}

namespace {

float channel(const Vec3f& v, int c) { return v[c]; }

// The normal equations of lambda_g * sum over groups of sum_{e in g} (x_e - mean_g)^2: per group
// of m active members, lambda_g * (I - 11^T / m) on its block (positive semi-definite, zero on
// the group mean, so the mean stays the data's). lambda_g = smoothing x the larger of `diag` and
// the mean of the group's reading diagonal (a bracket's readings of its members): the triangles of
// a light the brackets read follow the readings as firmly as those pin the read ones, instead of
// taking on their own the error the images' surfaces carry (ipt.lighting v17).
void add_group_smoothing(std::vector<double>& A, int n, const std::vector<int>& idx, const std::vector<int32_t>& group,
                         double smoothing, double diag, const std::vector<double>& reading_diagonal) {
  if (smoothing <= 0 || group.size() != idx.size()) return;
  std::map<int32_t, std::vector<int>> members;
  for (size_t e = 0; e < idx.size(); ++e)
    if (idx[e] >= 0) members[group[e]].push_back(idx[e]);
  for (const auto& [g, m] : members) {
    double read = 0;
    for (int a : m) read += reading_diagonal[size_t(a)];
    const double lambda = smoothing * std::max(diag, read / double(m.size()));
    const double inv = 1.0 / double(m.size());
    for (int a : m)
      for (int b : m) A[size_t(a) * n + b] += lambda * ((a == b ? 1.0 : 0.0) - inv);
  }
}

// A row's factor on its weight: 1, or a bracket reading's reading_weight where its own triangle
// is an emitter of T (0 where it is not: the row is left out).
double row_factor(const TransportMatrix& T, const std::vector<ShadingPoint>& points, size_t p) {
  const float r = points[p].reading_weight;
  if (r <= 0) return 1.0;
  return p < T.sees_emitter.size() && T.sees_emitter[p] ? double(r) : 0.0;
}

}  // namespace

double lighting_loss(const TransportMatrix& T, const std::vector<ShadingPoint>& points, const std::vector<Vec3f>& le,
                     const LightingOptions& o) {
  double sum = 0, rows = 0;
  for (size_t p = 0; p < T.rows(); ++p) {
    const double f = row_factor(T, points, p);
    if (f == 0) continue;
    rows += f;
    Vec3f L = T.radiance(p, le);
    for (int c = 0; c < 3; ++c) {
      double d;
      if (o.ldr) {
        float pred = o.crf.apply(c, points[p].exposure * channel(L, c));
        d = std::min(pred, o.clamp) - std::clamp(channel(points[p].observed, c), 0.0f, o.clamp);
      } else {
        d = channel(L, c) - channel(points[p].observed, c);
      }
      sum += f * d * d;
    }
  }
  return rows > 0 ? sum / (3 * rows) : 0.0;
}

size_t prune_dim_emitters(const std::vector<Vec3f>& le, const std::vector<int32_t>& column_group, float fraction,
                          std::vector<uint8_t>& active) {
  if (le.size() != column_group.size() || le.size() != active.size())
    throw std::invalid_argument("prune_dim_emitters: emission, group and active counts differ");
  float strongest = 0;
  for (size_t e = 0; e < le.size(); ++e)
    if (column_group[e] < 0) strongest = std::max(strongest, max_component(le[e]));
  const float cut = fraction * strongest;
  size_t pruned = 0;
  for (size_t e = 0; e < le.size(); ++e)
    if (active[e] && column_group[e] < 0 && !(max_component(le[e]) >= cut && max_component(le[e]) > 0)) {
      active[e] = 0;
      ++pruned;
    }
  return pruned;
}

std::vector<double> emitter_signal(const TransportMatrix& T) {
  std::vector<double> s(T.emitters, 0.0);
  for (size_t k = 0; k < T.col.size(); ++k) {
    const Vec3f& v = T.val[k];
    s[T.col[k]] += double(v.x) * v.x + double(v.y) * v.y + double(v.z) * v.z;
  }
  return s;
}

TransportMatrix merge_columns(const TransportMatrix& T, const std::vector<uint32_t>& column_of,
                              const std::vector<int32_t>& column_object) {
  if (column_of.size() != T.emitters) throw std::invalid_argument("merge_columns: one target column per emitter");
  for (uint32_t c : column_of)
    if (c >= column_object.size()) throw std::invalid_argument("merge_columns: target column out of range");
  TransportMatrix M;
  M.emitters = column_object.size();
  M.emitter_object = column_object;
  M.indirect = T.indirect;
  M.sees_emitter = T.sees_emitter;
  M.indirect_rays = T.indirect_rays;
  M.indirect_unseen_rays = T.indirect_unseen_rays;
  M.unseen_modelled = T.unseen_modelled;
  std::vector<std::pair<uint32_t, Vec3f>> row;
  for (size_t p = 0; p < T.rows(); ++p) {
    row.clear();
    for (uint64_t k = T.row_ptr[p]; k < T.row_ptr[p + 1]; ++k) row.emplace_back(column_of[T.col[k]], T.val[k]);
    std::sort(row.begin(), row.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 0; i < row.size(); ++i) {
      if (i > 0 && row[i].first == row[i - 1].first) {
        M.val.back() += row[i].second;
        continue;
      }
      M.col.push_back(row[i].first);
      M.val.push_back(row[i].second);
    }
    M.row_ptr.push_back(M.col.size());
  }
  return M;
}

std::vector<double> relative_residual_by_object(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                                const std::vector<Vec3f>& le, const LightingOptions& o,
                                                const std::vector<int32_t>& object_of_point, size_t objects) {
  std::vector<double> err(objects, 0.0), energy(objects, 0.0);
  std::vector<uint8_t> seen(objects, 0);
  for (size_t p = 0; p < T.rows() && p < object_of_point.size(); ++p) {
    const int32_t obj = object_of_point[p];
    const double f = row_factor(T, points, p);
    if (obj < 0 || size_t(obj) >= objects || f == 0) continue;
    Vec3f L = T.radiance(p, le);
    for (int c = 0; c < 3; ++c) {
      double pred, y;
      if (o.ldr) {
        pred = std::min(o.crf.apply(c, points[p].exposure * std::max(L[c], 0.0f)), o.clamp);
        y = std::clamp(points[p].observed[c], 0.0f, o.clamp);
      } else {
        pred = L[c];
        y = points[p].observed[c];
      }
      err[size_t(obj)] += f * (pred - y) * (pred - y);
      energy[size_t(obj)] += f * y * y;
    }
    seen[size_t(obj)] = 1;
  }
  std::vector<double> rel(objects, -1.0);
  for (size_t g = 0; g < objects; ++g)
    if (seen[g]) rel[g] = energy[g] > 0 ? std::sqrt(err[g] / energy[g]) : (err[g] > 0 ? 1.0 : 0.0);
  return rel;
}

std::vector<Vec3f> solve_linear(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                const LightingOptions& o, const std::vector<uint8_t>& active, SolveStats* stats) {
  SolveStats local;
  SolveStats& st = stats ? *stats : local;
  st = SolveStats{};
  const auto start = std::chrono::steady_clock::now();
  auto remaining = [&]() -> double {
    if (o.max_seconds <= 0) return 0;  // no limit
    double left = o.max_seconds - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return std::max(left, 1e-6);  // at least one sweep: the result is always a solution of some pass
  };
  const bool penalise = o.sparsity > 0 && o.penalised.size() == T.emitters;
  const double kappa = std::sqrt(std::max(o.sparsity, 0.0));
  const int E = int(T.emitters);
  std::vector<Vec3f> le(E, Vec3f(0));
  // Compact index over active emitters.
  std::vector<int> idx(E, -1);
  int n = 0;
  for (int e = 0; e < E; ++e)
    if (active[e]) idx[e] = n++;
  if (n == 0) return le;
  // A clamped LDR pixel (obs >= clamp) is a lower bound: the clamped loss charges
  // (clamp - CRF(L))^2 while the prediction is below the clamp and nothing above it. Leaving such
  // pixels out entirely drops exactly the brightest, most informative pixels next to the lights
  // and biases the emission low (the demo's emitters came out at 0.6-0.8 of the truth, see
  // docs/inverse-rendering.md). So the clamped pixels join as an active set: solve, add the
  // clamped pixels whose prediction falls below the clamp with the clamp as their target, re-solve,
  // until the set stops changing.
  for (int c = 0; c < 3; ++c) {
    std::vector<uint8_t> bound(T.rows(), 0);  // clamped pixel currently in the system
    std::vector<double> pred(T.rows(), -1.0);  // radiance predicted by the previous pass (-1: none yet)
    std::vector<double> x;
    for (int pass = 0; pass < kClampPasses; ++pass) {
      if (pass > 0 && st.timed_out) break;  // keep the last pass's solution
      std::vector<double> A(size_t(n) * n, 0.0), b(n, 0.0);
      // The scales of the sparsity prior, the ridge and the smoothing: the energy, sum w (y -
      // indirect)^2, and the mean diagonal of the image rows in the system. A bracket's readings
      // are left out of both: weighed as measurements of the lights, a few dozen of them outweigh
      // the whole image, and counted here they would switch off every never-observed piece and
      // stiffen the ridge of every emitter they do not read. Their own diagonal scales only the
      // smoothing of the lights they read (add_group_smoothing).
      double data_energy = 0;
      std::vector<double> reading_diagonal(n, 0.0);
      for (size_t p = 0; p < T.rows(); ++p) {
        const double factor = row_factor(T, points, p);
        if (factor == 0) continue;
        const bool image_row = points[p].reading_weight <= 0;
        float obs = channel(points[p].observed, c);
        double y, w;
        if (o.ldr) {
          if (obs >= o.clamp && !bound[p]) continue;
          float ex = points[p].exposure;
          y = o.crf.inverse(c, std::min(obs, o.clamp)) / ex;
          // The weight at the previous prediction, not at the (noisy) observation: weights taken
          // at the data favour pixels whose noise made them dark (the CRF is steepest there) and
          // bias the emission low; re-weighting at the prediction is Gauss-Newton on the LDR loss.
          double at = pred[p] >= 0 ? std::min(pred[p], y * 4.0) : y;
          double slope = o.crf.derivative(c, std::min(1.0f, ex * float(at))) * ex;
          w = slope * slope * factor;
        } else {
          y = obs;
          w = factor;
        }
        double r = y - channel(T.indirect[p], c);
        if (image_row) data_energy += w * r * r;
        for (uint64_t i = T.row_ptr[p]; i < T.row_ptr[p + 1]; ++i) {
          int a = idx[T.col[i]];
          if (a < 0) continue;
          double ta = channel(T.val[i], c);
          b[a] += w * ta * r;
          if (!image_row) reading_diagonal[size_t(a)] += w * ta * ta;  // A_aa's part: a row holds a column once
          for (uint64_t j = T.row_ptr[p]; j < T.row_ptr[p + 1]; ++j) {
            int bb = idx[T.col[j]];
            if (bb >= 0) A[size_t(a) * n + bb] += w * ta * channel(T.val[j], c);
          }
        }
      }
      double diag = 0, readings = 0;
      for (int i = 0; i < n; ++i) {
        diag += A[size_t(i) * n + i] - reading_diagonal[size_t(i)];
        readings += reading_diagonal[size_t(i)];
      }
      if (!(diag > 0)) diag = readings;  // readings only: their own diagonal
      diag /= n;
      if (penalise)  // the sparsity prior, at the data's own A_gg (before the ridge)
        for (int e = 0; e < E; ++e)
          if (idx[e] >= 0 && o.penalised[size_t(e)]) {
            const int g = idx[e];
            b[g] -= kappa * std::sqrt(std::max(A[size_t(g) * n + g], 0.0) * data_energy);
          }
      for (int i = 0; i < n; ++i)
        if (A[size_t(i) * n + i] > 0) A[size_t(i) * n + i] += o.ridge * diag;
      add_group_smoothing(A, n, idx, T.emitter_object, o.group_smoothing, diag, reading_diagonal);
      NnlsResult nr = nnls_normal_equations(A, b, n, o.max_sweeps, 1e-9, remaining());
      x = std::move(nr.x);
      st.nnls_calls++;
      st.sweeps += nr.sweeps;
      st.converged = st.converged && nr.converged;
      st.timed_out = st.timed_out || nr.timed_out;
      if (!o.ldr) break;
      // Update the predictions (weights) and the active set: a clamped pixel binds while its
      // prediction is below the clamp.
      bool changed = false;
      double moved = 0, size = 0;
      for (size_t p = 0; p < T.rows(); ++p) {
        if (row_factor(T, points, p) == 0) continue;
        double q = channel(T.indirect[p], c);
        for (uint64_t i = T.row_ptr[p]; i < T.row_ptr[p + 1]; ++i)
          if (idx[T.col[i]] >= 0) q += channel(T.val[i], c) * x[size_t(idx[T.col[i]])];
        q = std::max(q, 0.0);
        if (pred[p] >= 0) moved += std::abs(q - pred[p]);
        else moved += q;
        size += q;
        pred[p] = q;
        if (channel(points[p].observed, c) < o.clamp) continue;
        double target = o.crf.inverse(c, o.clamp) / points[p].exposure;
        uint8_t want = q < target ? 1 : 0;
        changed |= want != bound[p];
        bound[p] = want;
      }
      if (moved > 1e-4 * size) changed = true;
      if (!changed) break;
    }
    for (int e = 0; e < E; ++e)
      if (idx[e] >= 0) le[e][c] = float(x[size_t(idx[e])]);
  }
  return le;
}

std::vector<Vec3f> solve_linear_relaxed(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                        const LightingOptions& o, std::vector<uint8_t>& active, size_t* switched_off,
                                        SolveStats* stats) {
  SolveStats first, second;
  auto le = solve_linear(T, points, o, active, &first);
  size_t off = 0;
  bool any_left = false;
  if (o.sparsity > 0 && o.penalised.size() == T.emitters) {
    for (size_t e = 0; e < T.emitters; ++e) {
      if (!active[e] || !o.penalised[e]) continue;
      if (max_component(le[e]) > 0) {
        any_left = true;
      } else {
        active[e] = 0;
        ++off;
      }
    }
  }
  if (any_left) {
    LightingOptions plain = o;
    plain.sparsity = 0;
    le = solve_linear(T, points, plain, active, &second);
  }
  if (switched_off) *switched_off = off;
  if (stats) {
    *stats = first;
    stats->converged = first.converged && second.converged;
    stats->timed_out = first.timed_out || second.timed_out;
    stats->nnls_calls += second.nnls_calls;
    stats->sweeps += second.sweeps;
  }
  return le;
}

std::vector<Vec3f> solve_iterative(const TransportMatrix& T, const std::vector<ShadingPoint>& points,
                                   const LightingOptions& o, const std::vector<uint8_t>& active,
                                   std::vector<Vec3f> theta, std::vector<double>* loss_curve) {
  const size_t E = T.emitters;
  theta.resize(E, Vec3f(0));
  float scale = 1e-3f;
  for (size_t e = 0; e < E; ++e) scale = std::max(scale, max_component(theta[e]));
  const double lr = o.learning_rate * scale, b1 = 0.9, b2 = 0.999;
  std::vector<double> m(3 * E, 0.0), v(3 * E, 0.0), g(3 * E);
  std::vector<Vec3f> le(E);
  const double norm = T.rows() ? 1.0 / double(3 * T.rows()) : 0.0;
  for (int it = 0; it < o.iterations; ++it) {
    for (size_t e = 0; e < E; ++e) le[e] = active[e] ? vmax(theta[e], Vec3f(0)) : Vec3f(0);
    std::fill(g.begin(), g.end(), 0.0);
    double loss = 0;
    for (size_t p = 0; p < T.rows(); ++p) {
      const double f = row_factor(T, points, p);
      if (f == 0) continue;
      Vec3f L = T.radiance(p, le);
      float dL[3];
      for (int c = 0; c < 3; ++c) {
        double d, dd;
        if (o.ldr) {
          float ex = points[p].exposure, x = ex * channel(L, c);
          float pred = o.crf.apply(c, x);
          d = std::min(pred, o.clamp) - std::clamp(channel(points[p].observed, c), 0.0f, o.clamp);
          bool live = pred < o.clamp && x > 0 && x < 1;
          dd = live ? 2 * d * o.crf.derivative(c, x) * ex : 0.0;
        } else {
          d = channel(L, c) - channel(points[p].observed, c);
          dd = 2 * d;
        }
        loss += f * d * d;
        dL[c] = float(f * dd * norm);
      }
      for (uint64_t k = T.row_ptr[p]; k < T.row_ptr[p + 1]; ++k)
        for (int c = 0; c < 3; ++c) g[3 * T.col[k] + c] += double(dL[c]) * channel(T.val[k], c);
    }
    if (loss_curve) loss_curve->push_back(loss * norm);
    double bc1 = 1 - std::pow(b1, it + 1), bc2 = 1 - std::pow(b2, it + 1);
    for (size_t e = 0; e < E; ++e) {
      if (!active[e]) continue;
      for (int c = 0; c < 3; ++c) {
        size_t i = 3 * e + c;
        double gi = theta[e][c] > 0 ? g[i] : std::min(g[i], 0.0);  // max(theta, 0): only a push up revives it
        m[i] = b1 * m[i] + (1 - b1) * gi;
        v[i] = b2 * v[i] + (1 - b2) * gi * gi;
        theta[e][c] -= float(lr * (m[i] / bc1) / (std::sqrt(v[i] / bc2) + 1e-12));
      }
    }
  }
  for (size_t e = 0; e < E; ++e) le[e] = active[e] ? vmax(theta[e], Vec3f(0)) : Vec3f(0);
  return le;
}

}  // namespace iif::ipt

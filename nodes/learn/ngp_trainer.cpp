#include "learn/ngp_trainer.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "core/rng.h"

namespace iif {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr int kSegStride = 19;  // per candidate: 12 albedo + 2 roughness + 2 metallic + 3 logits

// Interleaves the low 10 bits of three integers (Morton / Z order).
uint32_t spread10(uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}
uint32_t morton(const Vec3f& x) {
  auto q = [](float v) { return uint32_t(std::clamp(v, 0.0f, 1.0f) * 1023.0f); };
  return spread10(q(x.x)) | (spread10(q(x.y)) << 1) | (spread10(q(x.z)) << 2);
}
}  // namespace

std::vector<uint32_t> stable_order_by_key(const std::vector<uint32_t>& keys) {
  // LSD radix sort, three passes of 11 bits: a serial std::sort of (key, index) pairs was half
  // of a published-configuration step's batch preparation, which no other thread overlaps.
  constexpr int kBits = 11, kBuckets = 1 << kBits;
  const size_t n = keys.size();
  std::vector<uint32_t> order(n), next(n);
  for (size_t i = 0; i < n; ++i) order[i] = uint32_t(i);
  std::vector<size_t> start(kBuckets);
  for (int shift = 0; shift < 32; shift += kBits) {
    std::fill(start.begin(), start.end(), 0);
    for (uint32_t k : keys) ++start[(k >> shift) & (kBuckets - 1)];
    size_t sum = 0;
    for (size_t& c : start) sum += std::exchange(c, sum);
    for (uint32_t i : order) next[start[(keys[i] >> shift) & (kBuckets - 1)]++] = i;
    order.swap(next);
  }
  return order;
}

struct NgpTrainer::Slot {
  std::vector<float> mlp;            // dL/d MLP weights of this slot's rays
  std::vector<float> seg;            // [S][K * 19] transform + logit gradients
  std::vector<int32_t> seg_count;    // [S] valid rays per segment in this slot
  std::vector<int32_t> touched;      // segments with seg_count > 0, in first-touch order
  double data = 0, label = 0;
  std::vector<float> x, h1, h2, o, dO;
};

NgpTrainer::~NgpTrainer() = default;

NgpTrainer::NgpTrainer(const NgpProblem& problem, const NgpTrainConfig& config, Alignment initial)
    : problem_(problem), config_(config), model_(config.grid, problem.cube, config.seed), align_(std::move(initial)) {
  S_ = int(problem.num_segments());
  K_ = problem.K;
  if (K_ < 1 || K_ > kMaxCandidates)
    throw std::invalid_argument("ngp trainer: K must be in [1, " + std::to_string(kMaxCandidates) + "], got " +
                                std::to_string(K_));
  if (align_.S != S_ || align_.K != K_)
    throw std::invalid_argument("ngp trainer: alignment has S=" + std::to_string(align_.S) + ", K=" +
                                std::to_string(align_.K) + "; the problem has S=" + std::to_string(S_) +
                                ", K=" + std::to_string(K_));
  const size_t SK = size_t(S_) * K_;
  if (align_.albedo.size() != SK * 12 || align_.roughness.size() != SK * 2 || align_.metallic.size() != SK * 2 ||
      align_.logits.size() != SK * 3)
    throw std::invalid_argument("ngp trainer: alignment arrays do not match S x K");
  if (config.batch < 1 || config.epochs < 0) throw std::invalid_argument("ngp trainer: batch >= 1, epochs >= 0");
  if (!(config.tau_floor > 0.0f)) throw std::invalid_argument("ngp trainer: tau_floor must be > 0");
  if (config.footprint_samples < 1 || config.footprint_samples > NgpModel::kBlock)
    throw std::invalid_argument("ngp trainer: footprint_samples must be in [1, 64]");
  footprint_ = config.footprint_samples;
  // Sanitise the initial transforms: a non-finite entry becomes its identity value.
  for (size_t i = 0; i < align_.albedo.size(); ++i)
    if (!std::isfinite(align_.albedo[i])) {
      const size_t e = i % 12;
      align_.albedo[i] = (e % 4 == e / 4) ? 1.0f : 0.0f;
      ++sanitised_;
    }
  for (auto* v : {&align_.roughness, &align_.metallic})
    for (size_t i = 0; i < v->size(); ++i)
      if (!std::isfinite((*v)[i])) {
        (*v)[i] = (i % 2 == 0) ? 1.0f : 0.0f;
        ++sanitised_;
      }
  for (float& z : align_.logits)
    if (!std::isfinite(z)) {
      z = 0.0f;
      ++sanitised_;
    }
  if (config.reg_to_init) reg_anchor_.emplace(align_);

  grads_.grid.assign(model_.grid.num_params(), 0.0f);
  grads_.mlp.assign(model_.mlp.num_params(), 0.0f);
  grads_.albedo.assign(SK * 12, 0.0f);
  grads_.roughness.assign(SK * 2, 0.0f);
  grads_.metallic.assign(SK * 2, 0.0f);
  grads_.logits.assign(SK * 3, 0.0f);
  adam_grid_.resize(model_.grid.num_params());
  adam_mlp_.resize(model_.mlp.num_params());
  adam_albedo_.resize(SK * 12);
  adam_rough_.resize(SK * 2);
  adam_metal_.resize(SK * 2);
  adam_logits_.resize(SK * 3);
  if (config.lazy_grid_adam) touched_.assign((model_.grid.num_params() + 63) / 64, 0);

  const int nslots = config.slots > 0 ? config.slots : 2 * tbb::this_task_arena::max_concurrency();
  slots_.resize(size_t(std::max(1, nslots)));
  const int dim = model_.grid.output_dim();
  for (auto& s : slots_) {
    s.mlp.assign(model_.mlp.num_params(), 0.0f);
    s.seg.assign(SK * kSegStride, 0.0f);
    s.seg_count.assign(size_t(S_), 0);
    s.x.resize(size_t(NgpModel::kBlock) * dim);
    s.h1.resize(NgpModel::kBlock * Mlp::kHidden);
    s.h2.resize(NgpModel::kBlock * Mlp::kHidden);
    s.o.resize(NgpModel::kBlock * Mlp::kOut);
    s.dO.resize(NgpModel::kBlock * Mlp::kOut);
  }
}

float NgpTrainer::temperature(const NgpTrainConfig& c, float tau0, int64_t step) {
  double tau = tau0;
  if (c.tau_interval > 0) tau *= std::pow(double(c.tau_decay), double(step / c.tau_interval));
  return float(std::max(tau, double(c.tau_floor)));
}

float NgpTrainer::learning_rate(const NgpTrainConfig& c, int epoch) {
  if (c.lr_halving_epochs <= 0) return c.lr;
  return float(c.lr * std::pow(0.5, double(epoch / c.lr_halving_epochs)));
}

LossTerms NgpTrainer::evaluate(const TrainingRay* rays, size_t n, float tau_logit, float tau_err, Gradients* grads) {
  // Same kernel as step(), without the update. grads_ is zero between steps (Adam zeroes it).
  const LossTerms loss = forward_backward(rays, n, tau_logit, tau_err);
  if (grads) *grads = grads_;
  for (auto* v : {&grads_.grid, &grads_.mlp, &grads_.albedo, &grads_.roughness, &grads_.metallic, &grads_.logits})
    std::fill(v->begin(), v->end(), 0.0f);
  std::fill(touched_.begin(), touched_.end(), 0);
  return loss;
}

LossTerms NgpTrainer::forward_backward(const TrainingRay* rays, size_t n, float tau_logit, float tau_err) {
  LossTerms out;
  if (n % size_t(footprint_) != 0)
    throw std::invalid_argument("ngp trainer: the number of rays must be a multiple of footprint_samples");
  size_t valid = 0, valid_rays = 0;  // valid groups (training pixels with a valid sub-ray), valid rays
  for (size_t g = 0; g < n; g += size_t(footprint_)) {
    size_t m = 0;
    for (int j = 0; j < footprint_; ++j) m += rays[g + size_t(j)].valid ? 1 : 0;
    valid_rays += m;
    valid += m > 0 ? 1 : 0;
  }
  out.rays = valid;
  out.masked = n - valid_rays;
  if (valid == 0) return out;

  const int dim = model_.grid.output_dim();
  const int K = K_;
  const size_t seg_floats = size_t(K) * kSegStride;
  dfeat_.resize(n * size_t(dim));
  xnorm_.resize(n);
  for (size_t i = 0; i < n; ++i) xnorm_[i] = model_.cube.normalise(rays[i].position);

  const float inv_n = 1.0f / float(valid);
  const float scale_data = config_.w_data * inv_n / float(kChannels);
  const float scale_label = config_.w_label * inv_n / float(kGroups);
  const bool learn = config_.learn_alignment;
  const size_t P = slots_.size();

  // Rays come in groups of F consecutive sub-rays (one training pixel each, F = 1: one ray per
  // pixel as docs/method.md §5.2). A group's prediction is the mean of its valid sub-rays' heads,
  // the loss is evaluated once per group, and its head gradient is shared 1/m by the m valid
  // sub-rays.
  const int F = footprint_;
  const size_t G = n / size_t(F);
  const int groups_per_block = std::max(1, NgpModel::kBlock / F);
  auto t0 = Clock::now();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, P, 1),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
          Slot& slot = slots_[p];
          slot.data = slot.label = 0;
          const size_t gbegin = G * p / P, gend = G * (p + 1) / P;
          float cand[kMaxCandidates * kChannels], xbar[kMaxCandidates * kChannels], w[kMaxCandidates * kGroups];
          float dxbar[kMaxCandidates * kChannels], dlog[kMaxCandidates * kGroups];
          uint8_t pass[kMaxCandidates * kChannels];
          for (size_t g0 = gbegin; g0 < gend; g0 += size_t(groups_per_block)) {
            const int NG = int(std::min<size_t>(size_t(groups_per_block), gend - g0));
            const size_t b0 = g0 * size_t(F);
            const int B = NG * F;
            model_.grid.encode(&xnorm_[b0], size_t(B), slot.x.data());
            model_.mlp.forward(slot.x.data(), B, slot.h1.data(), slot.h2.data(), slot.o.data());
            for (int gi = 0; gi < NG; ++gi) {
              const int first = gi * F;
              int m = 0;
              PredictedLaplace pred{};
              for (int j = 0; j < F; ++j) {
                const TrainingRay& sub = rays[b0 + size_t(first + j)];
                if (!sub.valid) {
                  std::fill(slot.dO.data() + size_t(first + j) * Mlp::kOut,
                            slot.dO.data() + size_t(first + j + 1) * Mlp::kOut, 0.0f);
                  continue;
                }
                PredictedLaplace pj;
                predict_heads(slot.o.data() + size_t(first + j) * Mlp::kOut, pj);
                if (F == 1) {
                  pred = pj;
                } else {
                  for (int c = 0; c < kChannels; ++c) pred.mu[c] += pj.mu[c], pred.b[c] += pj.b[c];
                }
                ++m;
              }
              if (m == 0) continue;
              const TrainingRay& ray = rays[b0 + size_t(first)];
              if (F > 1) {
                const float inv_m = 1.0f / float(m);
                for (int c = 0; c < kChannels; ++c) pred.mu[c] *= inv_m, pred.b[c] *= inv_m;
              }
              const NgpProblem::View& view = problem_.views[ray.view];
              const int s = view.segment[ray.pixel];
              const size_t plane = size_t(view.width) * view.height;
              for (int k = 0; k < K; ++k) {
                const uint8_t* c = view.candidates + (size_t(k) * plane + ray.pixel) * kChannels;
                for (int ch = 0; ch < kChannels; ++ch) cand[k * kChannels + ch] = c[ch] * (1.0f / 255.0f);
              }
              const float* Ta = align_.albedo_at(s, 0);
              const float* Tr = align_.roughness_at(s, 0);
              const float* Tm = align_.metallic_at(s, 0);
              const float* z = align_.logits_at(s, 0);
              transform_candidates(cand, K, Ta, Tr, Tm, xbar, pass);
              ReferenceLaplace ref;
              reference_forward(xbar, z, K, tau_logit, w, ref);
              float dmu_p[kChannels], db_p[kChannels], dmu_q[kChannels], db_q[kChannels];
              double kl_sum = 0;
              for (int c = 0; c < kChannels; ++c) {
                float g[4];
                kl_sum += laplace_kl(ref.mu[c], ref.b[c], pred.mu[c], pred.b[c], g);
                dmu_p[c] = g[0] * scale_data;
                db_p[c] = g[1] * scale_data;
                dmu_q[c] = g[2] * scale_data / float(m);
                db_q[c] = g[3] * scale_data / float(m);
              }
              slot.data += kl_sum;
              for (int j = 0; j < F; ++j)
                if (rays[b0 + size_t(first + j)].valid)
                  predict_heads_backward(slot.o.data() + size_t(first + j) * Mlp::kOut, dmu_q, db_q,
                                         slot.dO.data() + size_t(first + j) * Mlp::kOut);
              if (slot.seg_count[s]++ == 0) slot.touched.push_back(s);
              if (learn) {
                std::fill(dxbar, dxbar + K * kChannels, 0.0f);
                std::fill(dlog, dlog + K * kGroups, 0.0f);
                slot.label += label_loss(pred.mu, xbar, z, K, tau_logit, tau_err, scale_label, dlog, &ref, w);
                reference_backward(xbar, w, K, tau_logit, ref, dmu_p, db_p, dxbar, dlog);
                float* g = slot.seg.data() + size_t(s) * seg_floats;
                transform_candidates_backward(cand, K, pass, dxbar, g, g + 12 * K, g + 14 * K);
                float* gz = g + 16 * K;
                for (int j = 0; j < K * kGroups; ++j) gz[j] += dlog[j];
              } else {
                slot.label += label_loss(pred.mu, xbar, z, K, tau_logit, tau_err, 0.0f, nullptr, &ref, w);
              }
            }
            model_.mlp.backward(slot.x.data(), slot.h1.data(), slot.h2.data(), slot.dO.data(), B, slot.mlp.data(),
                                dfeat_.data() + b0 * size_t(dim));
          }
        }
      },
      tbb::simple_partitioner());

  timing_.rays += since(t0);
  t0 = Clock::now();
  // Fixed-order reductions over slots.
  double data = 0, label = 0;
  std::fill(grads_.mlp.begin(), grads_.mlp.end(), 0.0f);
  seg_total_.resize(size_t(S_));
  std::vector<int32_t> touched_segments;
  for (Slot& slot : slots_) {
    data += slot.data;
    label += slot.label;
    for (size_t j = 0; j < slot.mlp.size(); ++j) grads_.mlp[j] += slot.mlp[j];
    std::fill(slot.mlp.begin(), slot.mlp.end(), 0.0f);
    for (int32_t s : slot.touched) {
      if (seg_total_[s] == 0) touched_segments.push_back(s);
      seg_total_[s] += slot.seg_count[s];
      slot.seg_count[s] = 0;
      float* g = slot.seg.data() + size_t(s) * seg_floats;
      if (learn) {
        const size_t sk = size_t(s) * K;
        for (int j = 0; j < 12 * K; ++j) grads_.albedo[sk * 12 + j] += g[j];
        for (int j = 0; j < 2 * K; ++j) grads_.roughness[sk * 2 + j] += g[12 * K + j];
        for (int j = 0; j < 2 * K; ++j) grads_.metallic[sk * 2 + j] += g[14 * K + j];
        for (int j = 0; j < 3 * K; ++j) grads_.logits[sk * 3 + j] += g[16 * K + j];
        std::fill(g, g + seg_floats, 0.0f);
      }
    }
    slot.touched.clear();
  }
  // Identity regulariser: mean over (ray, candidate) pairs = Σ_s n_s Σ_k R_sk / (N K).
  double reg = 0;
  for (int32_t s : touched_segments) {
    const float share = float(seg_total_[s]) * inv_n / float(K);
    seg_total_[s] = 0;
    for (int k = 0; k < K; ++k) {
      const size_t sk = size_t(s) * K + k;
      const float sc = learn ? config_.w_reg * share : 0.0f;
      const float *A = align_.albedo.data() + sk * 12, *r = align_.roughness.data() + sk * 2,
                  *m = align_.metallic.data() + sk * 2;
      float dA[12], dr[2], dm[2];
      if (config_.reg_to_init) {
        // R of T - T0 + identity: the same penalty measured from the initial transforms; its
        // gradient w.r.t. T is R's at that point (d(T - T0 + I)/dT = identity).
        const float *A0 = reg_anchor_->albedo.data() + sk * 12, *r0 = reg_anchor_->roughness.data() + sk * 2,
                    *m0 = reg_anchor_->metallic.data() + sk * 2;
        for (int e = 0; e < 12; ++e) dA[e] = A[e] - A0[e] + ((e % 4 == e / 4) ? 1.0f : 0.0f);
        dr[0] = r[0] - r0[0] + 1.0f, dr[1] = r[1] - r0[1];
        dm[0] = m[0] - m0[0] + 1.0f, dm[1] = m[1] - m0[1];
        A = dA, r = dr, m = dm;
      }
      reg += double(share) * identity_regularizer(A, r, m, sc, learn ? grads_.albedo.data() + sk * 12 : nullptr,
                                                  grads_.roughness.data() + sk * 2, grads_.metallic.data() + sk * 2);
    }
  }
  timing_.reduce += since(t0);
  t0 = Clock::now();
  model_.grid.backward(xnorm_.data(), n, dfeat_.data(), grads_.grid.data(),
                       touched_.empty() ? nullptr : touched_.data());
  timing_.grid_backward += since(t0);

  out.data = data / (double(valid) * kChannels);
  out.label = label / (double(valid) * kGroups);
  out.reg = reg;
  out.total = config_.w_data * out.data + config_.w_label * out.label + config_.w_reg * out.reg;
  return out;
}

LossTerms NgpTrainer::step(const TrainingRay* rays, size_t n, float lr, float tau_logit, float tau_err) {
  const LossTerms loss = forward_backward(rays, n, tau_logit, tau_err);
  if (loss.rays == 0) return loss;
  ++t_;
  const auto t0 = Clock::now();
  const AdamConfig& a = config_.adam;
  auto& gp = model_.grid.params();
  if (config_.lazy_grid_adam)
    adam_update_lazy(gp.data(), grads_.grid.data(), adam_grid_, gp.size(), touched_.data(), lr, t_, a);
  else
    adam_update(gp.data(), grads_.grid.data(), adam_grid_, gp.size(), lr, t_, a);
  auto& mp = model_.mlp.params();
  adam_update(mp.data(), grads_.mlp.data(), adam_mlp_, mp.size(), lr, t_, a);
  model_.mlp.refresh_transposes();
  if (config_.learn_alignment) {
    const float la = lr * config_.alignment_lr_ratio;
    if (config_.learn_transforms) {
      adam_update(align_.albedo.data(), grads_.albedo.data(), adam_albedo_, align_.albedo.size(), la, t_, a);
      if (config_.learn_scalar_transforms) {
        adam_update(align_.roughness.data(), grads_.roughness.data(), adam_rough_, align_.roughness.size(), la, t_, a);
        adam_update(align_.metallic.data(), grads_.metallic.data(), adam_metal_, align_.metallic.size(), la, t_, a);
      }
    }
    adam_update(align_.logits.data(), grads_.logits.data(), adam_logits_, align_.logits.size(), la, t_, a);
  }
  timing_.adam += since(t0);
  return loss;
}

void NgpTrainer::sample_batch(const NgpProblem::Pixel* pixels, size_t n, int epoch, int64_t step,
                              std::vector<TrainingRay>& out) {
  const int F = footprint_;
  // F sub-rays per pixel: stratified on an m x m grid when F = m^2 (F = 1: uniform in the pixel).
  int strata = 0;
  for (int m = 1; m * m <= F; ++m)
    if (m * m == F) strata = m;
  const size_t N = n * size_t(F);
  std::vector<RayRequest>& req = batch_requests_;
  req.resize(N);
  Pcg32 rng(mix_seed(config_.seed, uint64_t(epoch) + 1), uint64_t(step));
  for (size_t i = 0; i < n; ++i) {
    const auto& px = pixels[i];
    const int W = problem_.views[px.view].width;
    for (int j = 0; j < F; ++j) {
      RayRequest& q = req[i * size_t(F) + size_t(j)];
      q.view = px.view;
      q.pixel = px.pixel;
      const float ju = rng.uniform(), jv = rng.uniform();
      const float su = strata ? (float(j % strata) + ju) / float(strata) : ju;
      const float sv = strata ? (float(j / strata) + jv) / float(strata) : jv;
      q.u = float(px.pixel % uint32_t(W)) + su;
      q.v = float(px.pixel / uint32_t(W)) + sv;
    }
  }
  std::vector<RayHit>& hits = batch_hits_;
  hits.assign(N, RayHit{});  // a sampler need not write the misses' fields
  problem_.sampler(req.data(), N, hits.data());
  out.resize(N);
  for (size_t i = 0; i < N; ++i) {
    TrainingRay& r = out[i];
    r.view = req[i].view;
    r.pixel = req[i].pixel;
    r.position = hits[i].position;
    const int32_t s = problem_.views[r.view].segment[r.pixel];
    bool ok = hits[i].valid && is_finite(r.position) && s >= 0 && s < S_;
    if (ok && !problem_.segment_object.empty()) {
      const int32_t want = problem_.segment_object[size_t(s)];
      ok = want < 0 || hits[i].object < 0 || hits[i].object == want;
    }
    r.valid = ok;
  }
  if (config_.sort_batch) {
    // Sort whole groups by the Morton code of their first valid sub-ray.
    std::vector<uint32_t>& keys = batch_keys_;
    keys.resize(n);
    for (size_t i = 0; i < n; ++i) {
      uint32_t key = 0xffffffffu;
      for (int j = 0; j < F; ++j) {
        const TrainingRay& r = out[i * size_t(F) + size_t(j)];
        if (r.valid) {
          key = morton(model_.cube.normalise(r.position));
          break;
        }
      }
      keys[i] = key;
    }
    const std::vector<uint32_t> order = stable_order_by_key(keys);
    std::vector<TrainingRay>& sorted = batch_sorted_;
    sorted.resize(N);
    for (size_t i = 0; i < n; ++i)
      std::copy_n(out.begin() + ptrdiff_t(size_t(order[i]) * F), F, sorted.begin() + ptrdiff_t(i * F));
    out.swap(sorted);
  }
}

void NgpTrainer::train(const std::function<void(const EpochReport&)>& on_epoch,
                       const std::function<bool()>& should_stop) {
  const size_t P = problem_.pixels.size();
  const auto t0 = std::chrono::steady_clock::now();
  size_t rays_done = 0;
  std::vector<uint32_t> perm(P);
  std::vector<NgpProblem::Pixel> batch_pixels;
  std::vector<TrainingRay> rays;
  for (int epoch = 0; epoch < config_.epochs; ++epoch) {
    std::iota(perm.begin(), perm.end(), 0u);
    Pcg32 rng(mix_seed(config_.seed, 0x73687566ull, uint64_t(epoch)));  // "shuf"
    for (size_t i = P; i > 1; --i) std::swap(perm[i - 1], perm[rng.below(uint32_t(i))]);
    const float lr = learning_rate(config_, epoch);
    LossTerms sum;
    int steps = 0;
    float tl = 0, te = 0;
    for (size_t b0 = 0; b0 < P; b0 += size_t(config_.batch)) {
      if (should_stop && should_stop()) return;
      const size_t nb = std::min(P - b0, size_t(config_.batch));
      batch_pixels.resize(nb);
      for (size_t i = 0; i < nb; ++i) batch_pixels[i] = problem_.pixels[perm[b0 + i]];
      sample_batch(batch_pixels.data(), nb, epoch, t_, rays);
      tl = temperature(config_, config_.tau_logit, t_);
      te = temperature(config_, config_.tau_err, t_);
      const LossTerms l = step(rays.data(), rays.size(), lr, tl, te);
      masked_total_ += l.masked;
      rays_done += nb;
      sum.total += l.total;
      sum.data += l.data;
      sum.label += l.label;
      sum.reg += l.reg;
      sum.rays += l.rays;
      sum.masked += l.masked;
      ++steps;
    }
    if (steps > 0) {
      sum.total /= steps;
      sum.data /= steps;
      sum.label /= steps;
      sum.reg /= steps;
    }
    last_epoch_ = sum;
    train_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rays_per_second_ = train_seconds_ > 0 ? double(rays_done) / train_seconds_ : 0.0;
    if (on_epoch) {
      EpochReport rep;
      rep.epoch = epoch + 1;
      rep.epochs = config_.epochs;
      rep.step = t_;
      rep.loss = sum;
      rep.lr = lr;
      rep.tau_logit = tl;
      rep.tau_err = te;
      rep.seconds = train_seconds_;
      on_epoch(rep);
    }
  }
}

}  // namespace iif

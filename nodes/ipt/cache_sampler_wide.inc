// The cache sampler, W::N lanes at a time: the scalar sampler of cache_sampler.cpp operation for
// operation (same order, no FMA), so the same bits at every width (tested); only the random
// numbers are drawn scalar, in the scalar order. Included by cache_sampler.cpp once per target
// (SSE2, AVX2), each time inside a namespace that names its lane type W (cache_sampler_lanes.h)
// and, for AVX2, inside a target region: plain functions only (no templates, no lambdas), so
// that every function here is compiled for that target and inlines its lane operations.

using F = W::F;
constexpr int N = W::N;

struct WideVec3 {
  F x, y, z;
};

// One component of Frame::to_world: t * l.x + b * l.y + n * l.z, left to right.
inline F frame_row(float t, float b, float n, F lx, F ly, F lz) {
  return W::add(W::add(W::mul(W::splat(t), lx), W::mul(W::splat(b), ly)), W::mul(W::splat(n), lz));
}
inline WideVec3 to_world(const Frame& f, F lx, F ly, F lz) {
  return {frame_row(f.t.x, f.b.x, f.n.x, lx, ly, lz), frame_row(f.t.y, f.b.y, f.n.y, lx, ly, lz),
          frame_row(f.t.z, f.b.z, f.n.z, lx, ly, lz)};
}
inline F dot(const Vec3f& a, const WideVec3& b) {
  return W::add(W::add(W::mul(W::splat(a.x), b.x), W::mul(W::splat(a.y), b.y)), W::mul(W::splat(a.z), b.z));
}

// cos_sin_2pi of cache_sampler.cpp, lane-wise.
inline void cos_sin_2pi(F u, F& c, F& s) {
  const F t = W::add(W::mul(u, W::splat(4.0f)), W::splat(0.5f));
  const W::I q = W::truncate(t);
  const F a = W::mul(W::sub(W::sub(t, W::to_float(q)), W::splat(0.5f)), W::splat(1.57079632679f));
  const F a2 = W::mul(a, a);
  const F sa = W::mul(
      a, W::add(W::splat(1.0f),
                W::mul(a2, W::add(W::splat(-1.0f / 6), W::mul(a2, W::add(W::splat(1.0f / 120), W::mul(a2, W::splat(-1.0f / 5040))))))));
  const F ca = W::add(
      W::splat(1.0f),
      W::mul(a2, W::add(W::splat(-0.5f),
                        W::mul(a2, W::add(W::splat(1.0f / 24),
                                          W::mul(a2, W::add(W::splat(-1.0f / 720), W::mul(a2, W::splat(1.0f / 40320)))))))));
  const F odd = W::odd(q);
  c = W::xor_bits(W::select(odd, sa, ca), W::shift_left_30(W::and_int(W::add_int(q, 1), 2)));
  s = W::xor_bits(W::select(odd, ca, sa), W::shift_left_30(W::and_int(q, 2)));
}

// The next m samples' random numbers in the scalar order (u1, u2 per sample); lanes past m unused.
inline void draw(Pcg32& rng, int m, float* u1, float* u2) {
  for (int q = 0; q < N; ++q) {
    u1[q] = q < m ? rng.uniform() : 0.5f;
    u2[q] = q < m ? rng.uniform() : 0.5f;
  }
}

inline void store(const WideVec3& d, float* dx, float* dy, float* dz) {
  W::store(dx, d.x);
  W::store(dy, d.y);
  W::store(dz, d.z);
}

size_t sample_rays(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  const int L = int(o.levels.size());
  Pcg32 rng(o.seed, index);
  const Frame frame(cp.normal);
  size_t n = 0;
  alignas(32) float u1[N], u2[N], dx[N], dy[N], dz[N], w0[N], w1[N];
  const F zero = W::zero(), one = W::splat(1.0f);
  for (int s = 0; s < o.diffuse_spp; s += N) {
    const int m = std::min(N, o.diffuse_spp - s);
    draw(rng, m, u1, u2);
    F U1 = W::load(u1), c, sn;
    cos_sin_2pi(W::load(u2), c, sn);
    F r = W::sqrt(U1);
    store(to_world(frame, W::mul(r, c), W::mul(r, sn), W::sqrt(W::max(zero, W::sub(one, U1)))), dx, dy, dz);
    for (int q = 0; q < m; ++q) out[n++] = CacheSampleRay{Vec3f(dx[q], dy[q], dz[q]), 1.0f, 0.0f, 0};
  }
  const float nv = iif::dot(cp.normal, cp.wo);
  for (int l = 0; l < L; ++l) {
    if (!cp.specular && l != L - 1) continue;
    const auto [a2, k, g1v] = ggx_level_constants(o.levels[l], nv);
    const int spp = o.level_spp[l];
    if (nv <= 0) {  // nothing traced, but the stream advances as in the scalar code
      for (int s = 0; s < spp; ++s) rng.uniform(), rng.uniform();
      continue;
    }
    const F A2m1 = W::splat(a2 - 1.0f), K = W::splat(k), OneMinusK = W::splat(1.0f - k), G1V = W::splat(g1v), NV = W::splat(nv);
    for (int s = 0; s < spp; s += N) {
      const int m = std::min(N, spp - s);
      draw(rng, m, u1, u2);
      F U1 = W::load(u1);
      F cos2 = W::div(W::sub(one, U1), W::add(one, W::mul(A2m1, U1)));
      F cos_t = W::sqrt(W::max(zero, cos2)), sin_t = W::sqrt(W::max(zero, W::sub(one, cos2)));
      F c, sn;
      cos_sin_2pi(W::load(u2), c, sn);
      const WideVec3 h = to_world(frame, W::mul(sin_t, c), W::mul(sin_t, sn), cos_t);
      F vh = dot(cp.wo, h);
      F two_vh = W::mul(W::splat(2.0f), vh);  // wi = h * (2 vh) - wo
      const WideVec3 wi{W::sub(W::mul(h.x, two_vh), W::splat(cp.wo.x)), W::sub(W::mul(h.y, two_vh), W::splat(cp.wo.y)),
                        W::sub(W::mul(h.z, two_vh), W::splat(cp.wo.z))};
      F nl = dot(cp.normal, wi), nh = dot(cp.normal, h);
      const int valid = W::all_positive(vh, nl, nh) & ((1 << m) - 1);
      if (!valid) continue;
      // w = nl * g1v * vh / ((nl * (1 - k) + k) * nv * nh), f = (1 - vh)^5
      F w = W::div(W::mul(W::mul(nl, G1V), vh), W::mul(W::mul(W::add(W::mul(nl, OneMinusK), K), NV), nh));
      F mm = W::sub(one, vh), mm2 = W::mul(mm, mm);
      F f = W::mul(W::mul(mm2, mm2), mm);
      W::store(w0, W::mul(w, W::sub(one, f)));
      W::store(w1, W::mul(w, f));
      store(wi, dx, dy, dz);
      for (int q = 0; q < m; ++q)
        if (valid & (1 << q)) out[n++] = CacheSampleRay{Vec3f(dx[q], dy[q], dz[q]), w0[q], w1[q], 1 + l};
    }
  }
  return n;
}

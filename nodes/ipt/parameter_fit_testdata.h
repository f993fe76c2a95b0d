// Synthetic transport-cache data for the parameter-fit tests (parameter_fit_test, fit_guard_test).
#pragma once
#include <algorithm>

#include "core/rng.h"
#include "ipt/parameter_fit.h"

namespace iif::ipt::testdata {

// Random cache values that look like a room: D in [0.1, 0.6], S0/S1 smooth in roughness.
inline FitData make_fit_data(size_t n, size_t objects, uint64_t seed, float roughness_override = -1) {
  Pcg32 rng(seed, 0);
  FitData d;
  d.levels = {0.02f, 0.216f, 0.412f, 0.608f, 0.804f, 1.0f};
  d.objects = objects;
  for (size_t i = 0; i < n; ++i) {
    d.object.push_back(int32_t(i % objects));
    d.albedo.push_back(Vec3f(0.2f + 0.6f * rng.uniform(), 0.2f + 0.6f * rng.uniform(), 0.2f + 0.6f * rng.uniform()));
    d.roughness.push_back(roughness_override >= 0 ? roughness_override : 0.1f + 0.8f * rng.uniform());
    d.metallic.push_back(0.1f + 0.6f * rng.uniform());
    float D = 0.1f + 0.5f * rng.uniform();
    d.D.push_back(Vec3f(D, 0.9f * D, 0.8f * D));
    float spec = rng.uniform();
    for (size_t l = 0; l < d.levels.size(); ++l) {
      float r = d.levels[l];
      d.S0.push_back(Vec3f(D * (0.6f + spec * (1 - r))));
      d.S1.push_back(Vec3f(0.05f * D * (1 + spec * (1 - r))));
    }
    d.Le.push_back(Vec3f(0));
    d.exposure.push_back(1.0f);
    d.observed.push_back(Vec3f(0));
  }
  return d;
}

inline void render_observations(FitData& d, const FitParams& p, bool ldr) {
  FitOptions o;
  o.ldr = ldr;
  const int L = int(d.levels.size());
  for (size_t i = 0; i < d.size(); ++i) {
    Vec3f a;
    float r, m;
    apply_object_transform(&p.object[size_t(d.object[i]) * kObjectParams], d.albedo[i], d.roughness[i],
                           d.metallic[i], a, r, m);
    int l = 0;
    while (l < L - 2 && r > d.levels[l + 1]) ++l;
    float u = (r - d.levels[l]) / (d.levels[l + 1] - d.levels[l]);
    for (int c = 0; c < 3; ++c) {
      float s0 = (1 - u) * d.S0[i * L + l][c] + u * d.S0[i * L + l + 1][c];
      float s1 = (1 - u) * d.S1[i * L + l][c] + u * d.S1[i * L + l + 1][c];
      float kd = a[c] * (1 - m), ks = 0.04f * (1 - m) + a[c] * m;
      float Lc = kd * d.D[i][c] + ks * s0 + s1 + d.Le[i][c];
      d.observed[i][c] = ldr ? p.crf.apply(c, std::clamp(d.exposure[i] * Lc, 0.0f, 1.0f)) : Lc;
    }
  }
}

}  // namespace iif::ipt::testdata

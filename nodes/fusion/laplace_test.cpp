// The shared Laplace forward kernel (fusion/laplace_kernel.h, docs/method.md §3–4) against
// hand-computed values, and laplace_reference_maps() against hand values and the pre-refactor
// golden. The backward passes built on the kernel are tested in nodes/learn/laplace_test.cpp.
#include "fusion/laplace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

// The golden was written by the implementation before the forward pass was shared, which summed
// the mixture mean and the softmax in double; the shared kernel (the trainer's) sums in float.
// Everything else (transforms, clamps, median selection, floors, non-finite logits) is the same
// arithmetic, so the maps differ only by float rounding of K-term sums (b_ref, an order
// statistic of |x̄ − μ|, moves by at most |Δμ|). Measured: K = 1 bit-identical, max |diff|
// 1.2e-7 at K = 4, 1.8e-7 at K = 16, 3.0e-7 at K = 70; the test allows 1e-6.
constexpr double kGoldenTolerance = 1e-6;

TEST(LaplaceKernel, SoftmaxUniformAtZeroAndMatchesExp) {
  float z[4] = {0, 0, 0, 0}, w[4];
  EXPECT_NEAR(softmax_tempered(z, 1, 4, 1.0f, w, 1), std::log(4.0), 1e-6);
  for (float v : w) EXPECT_FLOAT_EQ(v, 0.25f);
  float z2[3] = {1.0f, 2.0f, 0.5f};
  const float lse = softmax_tempered(z2, 1, 3, 1.0f, w, 1);
  const double e0 = std::exp(1.0), e1 = std::exp(2.0), e2 = std::exp(0.5), s = e0 + e1 + e2;
  EXPECT_NEAR(w[0], e0 / s, 1e-6);
  EXPECT_NEAR(w[1], e1 / s, 1e-6);
  EXPECT_NEAR(w[2], e2 / s, 1e-6);
  EXPECT_NEAR(lse, std::log(s), 1e-6);
  // 1/τ = 2: weights ∝ exp(2 z), written with a stride.
  float ws[6] = {};
  softmax_tempered(z2, 1, 3, 2.0f, ws, 2);
  const double f0 = std::exp(2.0), f1 = std::exp(4.0), f2 = std::exp(1.0);
  EXPECT_NEAR(ws[2], f1 / (f0 + f1 + f2), 1e-6);
  EXPECT_EQ(ws[1], 0.0f);
}

TEST(LaplaceKernel, SoftmaxStrideAndNonFiniteLogitsAreAbsent) {
  // logits laid out [K][3]; group 1 read with stride 3.
  float z[6] = {0, 5, 0, 0, std::numeric_limits<float>::quiet_NaN(), 0}, w[2];
  EXPECT_FLOAT_EQ(softmax_tempered(z + 1, 3, 2, 1.0f, w, 1), 5.0f);
  EXPECT_FLOAT_EQ(w[0], 1.0f);
  EXPECT_FLOAT_EQ(w[1], 0.0f);
  // +Inf is absent too (not a winner): only the finite logit counts.
  float mixed[3] = {std::numeric_limits<float>::infinity(), 0.5f, -std::numeric_limits<float>::infinity()};
  float w3[3];
  softmax_tempered(mixed, 1, 3, 1.0f, w3, 1);
  EXPECT_EQ(w3[0], 0.0f);
  EXPECT_EQ(w3[1], 1.0f);
  EXPECT_EQ(w3[2], 0.0f);
  float bad[2] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()};
  EXPECT_NEAR(softmax_tempered(bad, 1, 2, 1.0f, w, 1), std::log(2.0), 1e-6);  // none present: uniform
  EXPECT_FLOAT_EQ(w[0], 0.5f);
  EXPECT_FLOAT_EQ(w[1], 0.5f);
}

TEST(LaplaceKernel, TemperatureFloor) {
  EXPECT_EQ(floored_temperature(1e-3f), 1e-3f);
  EXPECT_EQ(floored_temperature(kMinTemperature), kMinTemperature);
  EXPECT_EQ(floored_temperature(1e-9f), kMinTemperature);
  EXPECT_EQ(floored_temperature(0.0f), kMinTemperature);
  EXPECT_EQ(floored_temperature(-1.0f), kMinTemperature);
  EXPECT_EQ(floored_temperature(std::numeric_limits<float>::quiet_NaN()), kMinTemperature);
  // Below the floor reference_forward() is the floor's: finite, one-hot on the largest logit.
  const int K = 3;
  const float xbar[K * kChannels] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f,  //
                                     0.6f, 0.7f, 0.8f, 0.9f, 1.0f,  //
                                     0.0f, 0.1f, 0.2f, 0.3f, 0.4f};
  const float logits[K * kGroups] = {1.0f, 2.0f, 0.5f, 2.0f, 1.0f, 0.5f, 0.5f, 0.5f, 0.6f};
  float w0[K * kGroups], wf[K * kGroups];
  for (float tau : {1e-9f, 0.0f, -2.0f}) {
    ReferenceLaplace r0, rf;
    reference_forward(xbar, logits, K, tau, w0, r0);
    reference_forward(xbar, logits, K, kMinTemperature, wf, rf);
    for (int i = 0; i < K * kGroups; ++i) {
      ASSERT_TRUE(std::isfinite(w0[i])) << tau;
      EXPECT_EQ(w0[i], wf[i]) << tau;
    }
    for (int c = 0; c < kChannels; ++c) {
      EXPECT_EQ(r0.mu[c], rf.mu[c]);
      EXPECT_EQ(r0.b[c], rf.b[c]);
    }
  }
  // albedo one-hot on k = 1, roughness on k = 0, metallic on k = 2
  EXPECT_EQ(w0[1 * kGroups + 0], 1.0f);
  EXPECT_EQ(w0[0 * kGroups + 1], 1.0f);
  EXPECT_EQ(w0[2 * kGroups + 2], 1.0f);
}

TEST(LaplaceKernel, ReferenceByHand) {
  // K = 4. Albedo and roughness logits 0 (uniform); metallic logits one-hot on k = 3 (exp(−200)
  // is 0 in float). Albedo R values 0.1 0.2 0.3 0.8: mu = 0.35, |x-mu| = .25 .15 .05 .45,
  // lower median = 0.15 (candidate 1). Roughness all 0.5: b at the 0.01 floor.
  const int K = 4;
  const float x[K * 5] = {0.1f, 0.5f, 0.5f, 0.5f, 0.0f,  //
                          0.2f, 0.5f, 0.5f, 0.5f, 0.0f,  //
                          0.3f, 0.5f, 0.5f, 0.5f, 0.0f,  //
                          0.8f, 0.5f, 0.5f, 0.5f, 1.0f};
  float z[K * 3] = {};
  z[3 * 3 + 2] = 200.0f;
  float w[K * 3];
  ReferenceLaplace ref;
  reference_forward(x, z, K, 1.0f, w, ref);
  EXPECT_NEAR(ref.mu[0], 0.35f, 1e-6);
  EXPECT_NEAR(ref.b[0], 0.15f, 1e-6);
  EXPECT_EQ(ref.median_k[0], 1);
  EXPECT_FALSE(ref.floored[0]);
  EXPECT_NEAR(ref.mu[1], 0.5f, 1e-6);
  EXPECT_FLOAT_EQ(ref.b[1], kScaleFloor);
  EXPECT_TRUE(ref.floored[1]);
  EXPECT_NEAR(ref.mu[3], 0.5f, 1e-6);
  EXPECT_FLOAT_EQ(ref.b[3], kScaleFloor);
  EXPECT_EQ(ref.mu[4], 1.0f);  // one-hot on the candidate at 1
  // deviations 1 1 1 0 -> lower median of {0,1,1,1} = 1
  EXPECT_NEAR(ref.b[4], 1.0f, 1e-6);
  EXPECT_NEAR(ref.lse[0], std::log(4.0), 1e-6);
  EXPECT_NEAR(ref.lse[2], 200.0, 1e-4);
}

TEST(LaplaceKernel, MedianOfOddKAndOneCandidate) {
  // K = 3 uniform, one channel 0, 0.3, 0.9: mu = 0.4, deviations .4 .1 .5 -> median 0.4 (k = 0).
  float x[3 * 5] = {}, z[3 * 3] = {}, w[3 * 3];
  x[0] = 0.0f, x[5] = 0.3f, x[10] = 0.9f;
  ReferenceLaplace ref;
  reference_forward(x, z, 3, 1.0f, w, ref);
  EXPECT_NEAR(ref.mu[0], 0.4f, 1e-6);
  EXPECT_NEAR(ref.b[0], 0.4f, 1e-6);
  EXPECT_EQ(ref.median_k[0], 0);
  // K = 1: the candidate itself, zero spread -> the floor.
  const float one[5] = {0.2f, 0.4f, 0.6f, 0.8f, 1.0f};
  float z1[3] = {0.3f, -1.0f, 7.0f}, w1[3];
  reference_forward(one, z1, 1, 1.0f, w1, ref);
  for (int c = 0; c < 5; ++c) {
    EXPECT_EQ(ref.mu[c], one[c]);
    EXPECT_EQ(ref.b[c], kScaleFloor);
    EXPECT_EQ(ref.median_k[c], 0);
  }
  // The scratch overload (any K) gives the same as the stack one.
  std::pair<float, int> dev[3];
  ReferenceLaplace r2;
  float w2[9];
  reference_forward(x, z, 3, 0.7f, w, ref);
  reference_forward(x, z, 3, 0.7f, w2, r2, dev);
  for (int c = 0; c < 5; ++c) {
    EXPECT_EQ(ref.mu[c], r2.mu[c]);
    EXPECT_EQ(ref.b[c], r2.b[c]);
    EXPECT_EQ(ref.median_k[c], r2.median_k[c]);
  }
}

TEST(LaplaceKernel, TheMedianIsNthElementsPairWithTiesToTheLowerCandidate) {
  // The rank-counting selection (K <= 32) and nth_element (above) against nth_element on the
  // (deviation, candidate) pairs, for odd and even K, on candidates quantised to a few levels
  // so that equal deviations are common.
  Pcg32 rng(2024, 7);
  for (int K : {1, 2, 3, 4, 15, 16, 17, 32, 33, 48}) {
    std::vector<float> x(size_t(K) * kChannels), z(size_t(K) * kGroups, 0.0f), w(size_t(K) * kGroups);
    std::vector<std::pair<float, int>> scratch{size_t(K)};
    for (int trial = 0; trial < 200; ++trial) {
      for (float& v : x) v = float(rng.below(5)) * 0.25f;
      for (float& v : z) v = trial % 2 ? rng.uniform() : 0.0f;  // uniform weights half the time
      ReferenceLaplace ref;
      reference_forward(x.data(), z.data(), K, 1.0f, w.data(), ref, scratch.data());
      const int mid = (K - 1) / 2;
      for (int c = 0; c < kChannels; ++c) {
        std::vector<std::pair<float, int>> dev;
        for (int k = 0; k < K; ++k) dev.push_back({std::fabs(x[size_t(k) * kChannels + c] - ref.mu[c]), k});
        std::nth_element(dev.begin(), dev.begin() + mid, dev.end());
        ASSERT_EQ(ref.median_k[c], dev[mid].second) << "K " << K << " trial " << trial << " channel " << c;
        ASSERT_EQ(ref.b[c], std::max(dev[mid].first, kScaleFloor));
      }
    }
  }
}

TEST(LaplaceKernel, TransformsClampAndReportWhere) {
  const float T[12] = {2, 0, 0, 0, 0, 1, 0, -0.5f, 0, 0, 1, 0.25f};
  const float r[2] = {1.0f, -0.5f}, m[2] = {0.5f, 0.1f};
  const float cand[5] = {0.7f, 0.3f, 0.9f, 0.3f, 0.4f};
  float xbar[5];
  uint8_t pass[5];
  transform_candidates(cand, 1, T, r, m, xbar, pass);
  EXPECT_FLOAT_EQ(xbar[0], 1.0f);  // 1.4 clamped
  EXPECT_FLOAT_EQ(xbar[1], 0.0f);  // -0.2 clamped
  EXPECT_FLOAT_EQ(xbar[2], 1.0f);  // 1.15 clamped
  EXPECT_FLOAT_EQ(xbar[3], kRoughnessMin);  // -0.2 clamped to 0.02
  EXPECT_FLOAT_EQ(xbar[4], 0.3f);
  EXPECT_EQ(pass[0] + pass[1] + pass[2] + pass[3], 0);
  EXPECT_EQ(pass[4], 1);
}

TEST(Laplace, ReferenceMapsUseSegmentsTransformsAndBackground) {
  // One 2x1 view, K = 2. Pixel 0 is segment 0, pixel 1 background.
  Candidates c;
  c.K = 2;
  c.views.resize(1);
  c.views[0].width = 2;
  c.views[0].height = 1;
  c.views[0].data = {51, 102, 153, 204, 0,  /*k0 p1*/ 9, 9, 9, 9, 9,
                     255, 255, 255, 255, 255, /*k1 p1*/ 9, 9, 9, 9, 9};
  Segments s;
  s.segments = {{0, 3, 1}};
  s.pixel_segment = {{0, -1}};
  Alignment a = Alignment::identity(1, 2);
  a.albedo_at(0, 1)[0] = 0.5f;  // candidate 1 red halved
  auto maps = laplace_reference_maps(c, s, a, 1.0f);
  ASSERT_EQ(maps.views.size(), 1u);
  const auto& m = maps.views[0];
  EXPECT_NEAR(m.albedo.at(0, 0, 0), 0.5f * (0.2f + 0.5f), 1e-6);
  EXPECT_NEAR(m.albedo.at(0, 0, 1), 0.5f * (0.4f + 1.0f), 1e-6);
  EXPECT_NEAR(m.albedo_scale.at(0, 0, 1), 0.3f, 1e-6);  // |x - mu| = 0.3 for both
  EXPECT_NEAR(m.roughness.at(0, 0), 0.5f * (0.8f + 1.0f), 1e-6);
  EXPECT_EQ(m.albedo.at(1, 0, 0), 0.0f);
  EXPECT_EQ(m.roughness_scale.at(1, 0), 0.0f);
  Alignment wrong = Alignment::identity(2, 2);
  EXPECT_THROW(laplace_reference_maps(c, s, wrong, 1.0f), std::invalid_argument);
}


// ---- Regression: the maps of the implementation before fusion and learn shared one kernel ----
// nodes/fusion/testdata/laplace_reference_maps.golden holds laplace_reference_maps() (what
// fusion.laplace_fit and fusion.parametric_only output) on the fixture below, written by this test
// with IIF_WRITE_LAPLACE_GOLDEN=<file> from the fusion-only implementation (double-precision
// mixture sums), before the forward pass moved into fusion/laplace_kernel.h. The fixture covers
// K = 1, even K (lower median), K > 64, temperatures below the floor, clamped transforms, zero
// spread (the 0.01 floor), non-finite logits, background pixels and two views.
struct GoldenCase {
  int K;
  float tau;
};
constexpr GoldenCase kGoldenCases[] = {{1, 1.0f}, {4, 1.0f}, {5, 0.3f}, {16, 1.0f}, {8, 1e-9f}, {70, 0.5f}};

struct MapsFixture {
  Candidates c;
  Segments s;
  Alignment a;
  explicit MapsFixture(int K) : a(Alignment::identity(5, K)) {}
};

MapsFixture golden_fixture(int K) {
  MapsFixture f(K);
  Pcg32 rng(2024, uint64_t(K));
  const int dims[2][2] = {{5, 4}, {3, 3}};
  // view 0 sees objects 0, 1, 2 (segments 0-2); view 1 objects 0, 3 (segments 3, 4).
  f.s.segments = {{0, 0, 0}, {0, 1, 0}, {0, 2, 0}, {1, 0, 0}, {1, 3, 0}};
  f.c.K = K;
  for (int v = 0; v < 2; ++v) {
    const int W = dims[v][0], H = dims[v][1];
    std::vector<int32_t> seg(size_t(W) * H);
    for (auto& id : seg) {
      const int r = int(rng.below(v == 0 ? 4 : 3)) - 1;  // -1 = background
      id = r < 0 ? -1 : (v == 0 ? r : 3 + r);
    }
    f.s.pixel_segment.push_back(seg);
    Candidates::PerView pv{W, H, std::vector<uint8_t>(size_t(K) * W * H * kCandidateChannels)};
    for (auto& b : pv.data) b = uint8_t(rng.below(256));
    // Segment 4: every candidate equal to candidate 0 (zero spread -> the 0.01 floor).
    for (int p = 0; p < W * H; ++p)
      if (seg[p] == 4)
        for (int k = 1; k < K; ++k)
          for (int ch = 0; ch < kCandidateChannels; ++ch)
            pv.data[(size_t(k) * W * H + p) * kCandidateChannels + ch] = pv.data[size_t(p) * kCandidateChannels + ch];
    f.c.views.push_back(std::move(pv));
  }
  for (float& v : f.a.albedo) v += 0.4f * (rng.uniform() - 0.5f);  // pushes some values past 0 and 1
  for (size_t i = 0; i < f.a.roughness.size(); i += 2) {
    f.a.roughness[i] = 0.7f + 0.6f * rng.uniform();
    f.a.roughness[i + 1] = 0.3f * (rng.uniform() - 0.5f);
    f.a.metallic[i] = 0.7f + 0.6f * rng.uniform();
    f.a.metallic[i + 1] = 0.3f * (rng.uniform() - 0.5f);
  }
  for (float& z : f.a.logits) z = 4.0f * (rng.uniform() - 0.5f);
  f.a.logits_at(1, 0)[1] = std::numeric_limits<float>::quiet_NaN();  // one absent roughness logit
  for (int k = 0; k < K; ++k)  // segment 2: every albedo logit non-finite -> uniform weights
    f.a.logits_at(2, k)[0] = k % 2 ? std::numeric_limits<float>::infinity() : std::numeric_limits<float>::quiet_NaN();
  return f;
}

// One line per (case, view, image): "K tau view name n v_0 ... v_{n-1}", values as %.9g (exact for float).
std::vector<std::pair<std::string, std::vector<float>>> golden_lines() {
  std::vector<std::pair<std::string, std::vector<float>>> out;
  for (const GoldenCase& gc : kGoldenCases) {
    const MapsFixture f = golden_fixture(gc.K);
    const MaterialMaps maps = laplace_reference_maps(f.c, f.s, f.a, gc.tau);
    for (size_t v = 0; v < maps.views.size(); ++v) {
      const ViewMaps& m = maps.views[v];
      const std::pair<const char*, const Image*> images[] = {
          {"albedo", &m.albedo},       {"albedo_scale", &m.albedo_scale}, {"roughness", &m.roughness},
          {"roughness_scale", &m.roughness_scale}, {"metallic", &m.metallic}, {"metallic_scale", &m.metallic_scale}};
      for (const auto& [name, im] : images) {
        char key[96];
        std::snprintf(key, sizeof key, "%d %.9g %zu %s", gc.K, double(gc.tau), v, name);
        out.emplace_back(key, im->data);
      }
    }
  }
  return out;
}

std::string golden_path() {
  const char* src = std::getenv("IIF_SOURCE_DIR");
  return std::string(src ? src : ".") + "/nodes/fusion/testdata/laplace_reference_maps.golden";
}

TEST(Laplace, ReferenceMapsMatchThePreRefactorGolden) {
  const auto lines = golden_lines();
  if (const char* write = std::getenv("IIF_WRITE_LAPLACE_GOLDEN")) {
    std::ofstream o(write);
    o << "# laplace_reference_maps() on golden_fixture() (nodes/fusion/laplace_test.cpp): K tau view image n values\n";
    for (const auto& [key, vals] : lines) {
      o << key << ' ' << vals.size();
      char buf[32];
      for (float x : vals) {
        std::snprintf(buf, sizeof buf, " %.9g", double(x));
        o << buf;
      }
      o << '\n';
    }
    ASSERT_TRUE(o.good()) << write;
    GTEST_SKIP() << "wrote " << write;
  }
  std::ifstream in(golden_path());
  ASSERT_TRUE(in.good()) << "cannot read " << golden_path();
  std::string line;
  size_t i = 0, values = 0, identical = 0;
  double max_diff = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    ASSERT_LT(i, lines.size()) << "golden has more lines than the fixture";
    std::istringstream ls(line);
    std::string K, tau, view, name;
    size_t n = 0;
    ls >> K >> tau >> view >> name >> n;
    const auto& [key, vals] = lines[i++];
    ASSERT_EQ(K + " " + tau + " " + view + " " + name, key);
    ASSERT_EQ(n, vals.size()) << key;
    for (size_t j = 0; j < n; ++j) {
      std::string tok;
      ls >> tok;
      const float want = std::strtof(tok.c_str(), nullptr);
      ++values;
      if (want == vals[j]) ++identical;
      const double d = std::fabs(double(want) - double(vals[j]));
      max_diff = std::max(max_diff, d);
      ASSERT_LE(d, kGoldenTolerance) << key << " value " << j << ": golden " << want << ", now " << vals[j];
    }
  }
  EXPECT_EQ(i, lines.size()) << "golden has fewer lines than the fixture";
  std::printf("golden: %zu values, %zu bit-identical, max |diff| %.3g\n", values, identical, max_diff);
}

}  // namespace
}  // namespace iif

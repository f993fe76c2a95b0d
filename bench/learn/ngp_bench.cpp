// NGP distribution matching benchmark (prints Markdown tables; numbers go to docs/benchmarks.md).
//
//   build-learn/bench/learn_ngp_bench [--threads N] [--quick] [--torch] [--no-scaling] [--no-demo]
//                                     [--demo-set-only [--steps N]] [--paper-size]
//
// 1. Throughput (rays/s of forward + backward + Adam, batch sampling and sorting included) at the
//    published configuration (L 32, 2^19 entries, batch 65536, K 16), and, with --torch, the same
//    configuration in bench/learn/torch_reference.py under /usr/bin/python3, same thread count;
//    prints the ratio. With --paper-size, the same configuration again on a problem of the
//    published scene's size (200 views of 640 x 320: 41 M pixels, 3.3 GB of 8-bit candidates
//    against the default problem's 0.9 M and 74 MB), to show what memory costs a real scene.
// 2. Scaling with levels, table size and batch size, with a time breakdown per step.
// 3. Demo-scale end-to-end runs (published defaults vs defaults scaled to the scene).
// 3b. Per-step throughput at graphs/sets/demo.json's configuration (L 16 at scale 1.35, 2^19,
//    batch 4096 pixels x 4 footprint sub-rays, lazy Adam): where a small batch's step goes
//    (--demo-set-only: just this table, --steps N steps per row).
// 4. Dense vs lazy Adam on the hash table: time per step and albedo error against the truth of
//    a textured synthetic scene (accuracy check of the lazy variant).
// The synthetic scene: V views, each looking at a patch of one face of a box; 4 objects per view
// (quadrants); K candidates with per-segment gain/offset errors, noise and one outlier candidate.
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "learn/ngp_trainer.h"

using namespace iif;

namespace {

Vec3f truth_albedo(const Vec3f& p) {
  return {0.2f + 0.6f * p.x, 0.5f + 0.25f * std::sin(9.0f * p.y + 3.0f * p.z), 0.3f + 0.4f * p.z * p.x};
}

struct Synthetic {
  int V, W, H, K;
  std::vector<std::vector<int32_t>> seg;
  std::vector<std::vector<uint8_t>> cand;
  NgpProblem problem;
  std::optional<Alignment> init;

  // Pixel (u, v) of view `view` -> a point on one face of the box [0.1, 0.9]^3.
  Vec3f point(int view, float u, float v) const {
    const int face = view % 6;
    const float off = 0.1f * float((view / 6) % 4);
    const float a = 0.1f + 0.5f * (u / W) + off, b = 0.1f + 0.5f * (v / H) + off;
    const float c = face < 3 ? 0.1f : 0.9f;
    switch (face % 3) {
      case 0: return {c, a, b};
      case 1: return {a, c, b};
      default: return {a, b, c};
    }
  }

  Synthetic(int V_, int W_, int H_, int K_) : V(V_), W(W_), H(H_), K(K_) {
    Pcg32 rng(42, 1);
    seg.assign(V, std::vector<int32_t>(size_t(W) * H));
    cand.assign(V, std::vector<uint8_t>(size_t(K) * W * H * 5));
    problem.K = K;
    for (int v = 0; v < V; ++v) {
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) seg[v][size_t(y) * W + x] = 4 * v + (x >= W / 2) + 2 * (y >= H / 2);
      for (int k = 0; k < K; ++k) {
        float gain[4][3], off[4][3];
        for (auto& g : gain)
          for (float& e : g) e = 1.0f + 0.3f * (rng.uniform() - 0.5f);
        for (auto& o : off)
          for (float& e : o) e = 0.1f * (rng.uniform() - 0.5f);
        const bool bad = k == K - 1 && K > 2;
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x) {
            const int o = (x >= W / 2) + 2 * (y >= H / 2);
            const Vec3f a = truth_albedo(point(v, x + 0.5f, y + 0.5f));
            uint8_t* p = &cand[v][((size_t(k) * H + y) * W + x) * 5];
            for (int c = 0; c < 3; ++c) {
              const float val = bad ? rng.uniform() : gain[o][c] * a[c] + off[o][c] + 0.04f * (rng.uniform() - 0.5f);
              p[c] = uint8_t(std::lround(std::clamp(val, 0.0f, 1.0f) * 255.0f));
            }
            p[3] = uint8_t(80 + 40 * o + (rng.next_u32() & 7));
            p[4] = uint8_t(o == 3 ? 220 : 5);
          }
      }
      problem.views.push_back({W, H, seg[v].data(), cand[v].data()});
      for (int o = 0; o < 4; ++o) problem.segment_object.push_back(-1);
      for (int i = 0; i < W * H; ++i) problem.pixels.push_back({uint32_t(v), uint32_t(i)});
    }
    problem.cube = SceneCube::from_bounds(0.1f, 0.9f);
    problem.sampler = [this](const RayRequest* req, size_t n, RayHit* out) {
      for (size_t i = 0; i < n; ++i) out[i] = {point(int(req[i].view), req[i].u, req[i].v), -1, true};
    };
    const int S = 4 * V;
    init.emplace(Alignment::identity(S, K));
  }
};

// Process CPU time (user + system): under a shared, overloaded machine, rays per CPU-second is a
// steadier estimate of what the code does on idle cores than wall time.
double cpu_now() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Throughput {
  double rays_per_second, rays_per_cpu_second, ms_rays, ms_reduce, ms_grid, ms_adam, ms_sample;
};

// Steps of `batch` rays after one warm-up step; sampling + sort included in the rate.
Throughput measure(const Synthetic& syn, NgpTrainConfig c, int steps) {
  NgpTrainer tr(syn.problem, c, *syn.init);
  std::vector<TrainingRay> rays;
  const size_t P = syn.problem.pixels.size();
  Pcg32 rng(1, 2);
  std::vector<NgpProblem::Pixel> px(size_t(c.batch));
  auto one = [&](int s, double& sample_time) {
    for (auto& p : px) p = syn.problem.pixels[rng.below(uint32_t(P))];
    const double t0 = now();
    tr.sample_batch(px.data(), px.size(), 0, s, rays);
    sample_time += now() - t0;
    tr.step(rays.data(), rays.size(), c.lr, 1.0f, 1.0f);
  };
  double ignored = 0, sample = 0;
  one(0, ignored);
  const auto before = tr.timing();
  const double t0 = now(), c0 = cpu_now();
  for (int s = 1; s <= steps; ++s) one(s, sample);
  const double dt = now() - t0, dc = cpu_now() - c0;
  const auto& t = tr.timing();
  const double k = 1000.0 / steps;
  return {double(c.batch) * steps / dt, double(c.batch) * steps / dc, (t.rays - before.rays) * k, (t.reduce - before.reduce) * k,
          (t.grid_backward - before.grid_backward) * k, (t.adam - before.adam) * k, sample * k};
}

void print_row(const char* label, const Throughput& t) {
  std::printf("| %s | %.0f | %.0f | %.1f | %.1f | %.1f | %.1f | %.1f |\n", label, t.rays_per_second,
              t.rays_per_cpu_second, t.ms_rays, t.ms_reduce,
              t.ms_grid, t.ms_adam, t.ms_sample);
}
void print_header(const char* what) {
  std::printf("\n| %s | rays/s (wall) | rays per CPU-s | ms rays fwd+bwd | ms reduce | ms table scatter | ms Adam | ms sampling |\n"
              "|---|---|---|---|---|---|---|---|\n",
              what);
}

struct TorchResult {
  double rays_per_second = 0, rays_per_cpu_second = 0;
};
TorchResult run_torch(const NgpTrainConfig& c, int K, int S, int threads, int steps) {
  char cmd[512];
  std::snprintf(cmd, sizeof cmd,
                "/usr/bin/python3 %s/bench/learn/torch_reference.py --levels %d --log2_table %d --batch %d --K %d "
                "--segments %d --threads %d --steps %d",
                IIF_SOURCE_DIR, c.grid.levels, c.grid.log2_table, c.batch, K, S, threads, steps);
  FILE* f = popen(cmd, "r");
  TorchResult r;
  if (!f) return r;
  char line[256];
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, "rays_per_second:", 16) == 0) r.rays_per_second = std::atof(line + 16);
    if (std::strncmp(line, "rays_per_cpu_second:", 20) == 0) r.rays_per_cpu_second = std::atof(line + 20);
  }
  pclose(f);
  return r;
}

// Albedo L1 error of the trained field at all pixel centres vs the truth.
double albedo_error(const Synthetic& syn, const NgpTrainer& tr) {
  std::vector<Vec3f> pts;
  for (const auto& p : syn.problem.pixels) pts.push_back(syn.point(int(p.view), p.pixel % syn.W + 0.5f, float(p.pixel / syn.W) + 0.5f));
  std::vector<PredictedLaplace> pred(pts.size());
  tr.model().predict(pts.data(), pts.size(), pred.data());
  double e = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3f a = truth_albedo(pts[i]);
    for (int c = 0; c < 3; ++c) e += std::fabs(pred[i].mu[c] - a[c]);
  }
  return e / (3.0 * pts.size());
}

// The published configuration (docs/method.md §5.5; graphs/sets/published.json): the trainer's
// defaults with the roughness and metallic transforms learned, which our default freezes (§5.6).
// Every configuration here starts from it, as the PyTorch reference and the numbers in
// docs/benchmarks.md do.
NgpTrainConfig published_config() {
  NgpTrainConfig c;
  c.learn_scalar_transforms = true;
  return c;
}

// graphs/sets/demo.json's fuse settings (what `iif demo` trains with).
NgpTrainConfig demo_set_config() {
  NgpTrainConfig c = published_config();
  c.batch = 4096;
  c.tau_interval = 20;
  c.epochs = 6;
  c.grid.log2_table = 19;
  c.grid.levels = 16;
  c.grid.per_level_scale = 1.35f;
  c.footprint_samples = 4;
  c.w_reg = 10.0f;
  c.reg_to_init = true;
  c.tau_floor = 0.1f;
  c.lazy_grid_adam = true;
  return c;
}

// Rates are training pixels per second (what fusion.ngp_match reports as rays_per_second); each
// pixel casts footprint_samples sub-rays.
void demo_set_table(const Synthetic& syn, int steps) {
  print_header("demo set (L 16 x1.35, 2^19, batch 4096 px x 4 sub-rays, K 16), per pixel");
  const NgpTrainConfig c = demo_set_config();
  print_row("demo set (lazy Adam)", measure(syn, c, steps));
  NgpTrainConfig dense = c;
  dense.lazy_grid_adam = false;
  print_row("demo set, dense Adam", measure(syn, dense, steps));
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2;
  bool quick = false, torch = false, scaling = true, demo = true, demo_set_only = false, paper_size = false;
  int demo_set_steps = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--torch")) torch = true;
    else if (!std::strcmp(argv[i], "--no-scaling")) scaling = false;
    else if (!std::strcmp(argv[i], "--no-demo")) demo = false;
    else if (!std::strcmp(argv[i], "--demo-set-only")) demo_set_only = true;
    else if (!std::strcmp(argv[i], "--paper-size")) paper_size = true;
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) demo_set_steps = std::atoi(argv[++i]);
  }
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // line-buffered: progress visible when redirected
  std::printf("NGP distribution matching benchmark, %d threads%s\n", threads, quick ? " (quick)" : "");
  const int K = 16;
  Synthetic syn(48, 160, 120, K);  // 921 600 pixels, 192 segments
  const int S = 4 * syn.V;
  const int steps = quick ? 2 : 4;
  if (demo_set_only) {
    demo_set_table(syn, demo_set_steps > 0 ? demo_set_steps : 40);
    return 0;
  }

  const NgpTrainConfig base = published_config();
  print_header("published config (L 32, 2^19, batch 65536, K 16)");
  const Throughput ours = measure(syn, base, steps);
  print_row("ours", ours);
  if (paper_size) {
    const Synthetic paper(200, 640, 320, K);
    print_row("ours, 200 x 640x320 problem", measure(paper, base, steps));
  }
  if (torch) {
    const TorchResult t = run_torch(base, K, S, threads, quick ? 1 : 2);
    std::printf("\ntorch reference (same config, %d threads): %.0f rays/s wall, %.0f rays per CPU-s; "
                "ours / torch = %.1fx (wall), %.1fx (CPU time)\n",
                threads, t.rays_per_second, t.rays_per_cpu_second,
                t.rays_per_second > 0 ? ours.rays_per_second / t.rays_per_second : 0.0,
                t.rays_per_cpu_second > 0 ? ours.rays_per_cpu_second / t.rays_per_cpu_second : 0.0);
  }
  NgpTrainConfig lazy = base;
  lazy.lazy_grid_adam = true;
  print_row("ours, lazy Adam", measure(syn, lazy, steps));
  NgpTrainConfig unsorted = base;
  unsorted.sort_batch = false;
  print_row("ours, unsorted batch", measure(syn, unsorted, steps));
  demo_set_table(syn, demo_set_steps > 0 ? demo_set_steps : (quick ? 10 : 40));

  if (scaling) {
    print_header("levels (2^19, batch 65536)");
    for (int L : {8, 16, 24, 32}) {
      NgpTrainConfig c = base;
      c.grid.levels = L;
      print_row(("L " + std::to_string(L)).c_str(), measure(syn, c, steps));
    }
    print_header("log2 table (L 32, batch 65536)");
    for (int T : {14, 16, 18, 19, 20}) {
      NgpTrainConfig c = base;
      c.grid.log2_table = T;
      print_row(("2^" + std::to_string(T)).c_str(), measure(syn, c, steps));
    }
    print_header("batch (L 32, 2^19)");
    for (int B : {4096, 16384, 65536, 131072}) {
      NgpTrainConfig c = base;
      c.batch = B;
      print_row(("batch " + std::to_string(B)).c_str(), measure(syn, c, std::max(steps, 65536 * steps / B / 2)));
    }
  }

  // Demo-scale runs: the demo scene's workload (32 views of 160 x 120, K 16) end to end with
  // train(), for the published defaults and for the defaults scaled to the scene.
  if (demo) {
    std::printf("\n| demo-scale run (32 x 160x120, K 16) | steps | seconds (wall) | CPU seconds / threads | albedo L1 vs truth |\n|---|---|---|---|---|\n");
    Synthetic demo_scene(32, 160, 120, 16);
    struct Variant {
      const char* name;
      NgpTrainConfig c;
    };
    std::vector<Variant> variants;
    variants.push_back({"published defaults (10 epochs, batch 65536, 2^19, L 32)", published_config()});
    NgpTrainConfig a = published_config();
    a.epochs = 6;
    a.batch = 16384;
    a.grid.log2_table = 17;
    a.tau_interval = 5;
    variants.push_back({"scaled: 6 epochs, batch 16384, 2^17, tau every 5 steps, L 32", a});
    NgpTrainConfig b = a;
    b.grid.levels = 16;
    variants.push_back({"scaled + L 16", b});
    for (auto& v : variants) {
      NgpTrainer tr(demo_scene.problem, v.c, *demo_scene.init);
      const double t0 = now(), c0 = cpu_now();
      tr.train();
      const double dt = now() - t0, dc = cpu_now() - c0;
      std::printf("| %s | %lld | %.1f | %.1f | %.4f |\n", v.name, (long long)tr.steps_taken(), dt, dc / threads,
                  albedo_error(demo_scene, tr));
    }
  }

  // Dense vs lazy Adam: accuracy of a short training on a smaller copy of the scene.
  std::printf("\n| hash-table optimiser | albedo L1 vs truth | CPU seconds |\n|---|---|---|\n");
  Synthetic small(24, 80, 60, 8);
  for (bool lz : {false, true}) {
    NgpTrainConfig c = published_config();
    c.grid.log2_table = 17;
    c.batch = 8192;
    c.epochs = quick ? 3 : 6;
    c.lr_halving_epochs = quick ? 1 : 2;
    c.tau_interval = 10;
    c.lazy_grid_adam = lz;
    NgpTrainer tr(small.problem, c, *small.init);
    const double c0 = cpu_now();
    tr.train();
    std::printf("| %s | %.4f | %.1f |\n", lz ? "lazy Adam" : "dense Adam", albedo_error(small, tr), cpu_now() - c0);
  }
  return 0;
}

// `iif demo`: the README's main command. Makes the synthetic demo scene when it is not there yet
// (kept beside the cache, so a second demo reuses it), runs graphs/iif.json on it through the
// same code path as `iif run`, and writes report.html: input views, raw candidate / fused /
// final material maps beside ground truth, re-renders, relit images, the metrics table and the
// per-node time table.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "command.h"
#include "core/image_io.h"
#include "fusion/material_maps.h"
#include "iif/cache.h"
#include "iif/values.h"
#include "run_graph_file.h"
#include "synth/dataset.h"

namespace iif::cli {
namespace {

namespace fs = std::filesystem;

// graphs/ beside the sources: $IIF_SOURCE_DIR, then upwards from the executable, then the cwd.
fs::path find_graphs_dir() {
  if (const char* src = std::getenv("IIF_SOURCE_DIR"); src && fs::exists(fs::path(src) / "graphs/iif.json"))
    return fs::path(src) / "graphs";
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (fs::path p = exe.parent_path(); !ec && !p.empty() && p != p.root_path(); p = p.parent_path())
    if (fs::exists(p / "graphs/iif.json")) return p / "graphs";
  if (fs::exists("graphs/iif.json")) return fs::absolute("graphs");
  throw std::runtime_error("cannot find graphs/iif.json (set IIF_SOURCE_DIR to the source folder)");
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

Image grey_to_rgb(const Image& im) {
  if (im.channels >= 3) return im;
  Image o(im.width, im.height, 3);
  for (size_t i = 0; i < im.pixels(); ++i)
    for (int c = 0; c < 3; ++c) o.data[i * 3 + c] = im.data[i * im.channels];
  return o;
}

// Tiles equally sized RGB images into rows x cols (missing ones stay black).
Image grid(const std::vector<std::vector<Image>>& rows) {
  int w = 0, h = 0;
  size_t cols = 0;
  for (const auto& r : rows) {
    cols = std::max(cols, r.size());
    for (const auto& im : r)
      if (!im.empty()) w = std::max(w, im.width), h = std::max(h, im.height);
  }
  Image out(int(cols) * (w + 2), int(rows.size()) * (h + 2), 3, 1.0f);
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < rows[r].size(); ++c) {
      if (rows[r][c].empty()) continue;
      Image im = grey_to_rgb(rows[r][c]);
      for (int y = 0; y < std::min(h, im.height); ++y)
        for (int x = 0; x < std::min(w, im.width); ++x)
          set_rgb(out, int(c) * (w + 2) + x, int(r) * (h + 2) + y, rgb_at(im, x, y));
    }
  return out;
}

Image try_read(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) return {};
  try {
    return read_image(p);
  } catch (const std::exception&) {
    return {};
  }
}

// Linear radiance/albedo shown as sRGB-ish (gamma 2.2) so dark maps stay readable.
Image display(const Image& im) {
  Image o = im;
  for (float& v : o.data) v = std::pow(std::clamp(v, 0.0f, 1.0f), 1.0f / 2.2f);
  return o;
}

// A run metric by its full name (node.metric), if the run has it.
std::optional<double> find_metric(const RunResult& result, const std::string& name) {
  auto it = result.metrics.find(name);
  if (it == result.metrics.end()) return std::nullopt;
  return it->second;
}

// How well the lighting whose emitters the outputs use explains the images: graphs/iif.json's
// re-solve with the fitted materials (node `resolve_lighting`), else the final pass's solve with
// the fused materials (node `lighting`, in graphs without the re-solve). Its per-object relative
// residual (metrics <node>.residual.<object>), the objects above its unexplained_threshold
// flagged, and the emitters it placed on never-observed surfaces.
void write_lighting_section(std::ostringstream& h, const RunResult& result) {
  const bool resolved = result.metrics.count("resolve_lighting.residual") > 0;
  const std::string node = resolved ? "resolve_lighting." : "lighting.";
  const std::string residual = node + "residual.", power = node + "unobserved_power.";
  auto metric = [&](const std::string& k, double fallback) { return find_metric(result, node + k).value_or(fallback); };
  std::vector<std::pair<double, std::string>> rows;
  for (const auto& [name, value] : result.metrics)
    if (name.rfind(residual, 0) == 0) rows.emplace_back(value, name.substr(residual.size()));
  if (rows.empty()) return;
  std::sort(rows.rbegin(), rows.rend());
  const double threshold = metric("unexplained_threshold", 0.3);
  h << "<h2>Lighting: how well it explains the images</h2><p>Per object, the relative residual "
       "sqrt(&Sigma;(rendered - observed)<sup>2</sup> / &Sigma;observed<sup>2</sup>) of the training pixels "
       "re-rendered under the solved lighting with the "
    << (resolved ? "fitted materials (the lighting re-solved after the fit, node resolve_lighting)"
                 : "fused materials (node lighting)")
    << " (one bounce + surface light field, the lighting solve's own model; LDR values after the camera "
       "response). All pixels: "
    << metric("residual", NAN) << ". Objects above " << threshold
    << " are <b>unexplained</b>: their light (or material) is not what the solve found. Emitters placed on "
       "surfaces no view observes: "
    << metric("unobserved_kept", 0) << " (total power " << metric("unobserved_power", 0)
    << ", as 2&pi; &middot; radiance &middot; area). Indirect rays that landed on a surface no view saw: "
    << std::round(1000 * metric("indirect_unseen_fraction", 0)) / 10
    << " % (their light is that surface's diffuse reflection under the frozen materials).</p>\n<table><tr><th>object</th><th>relative residual</th><th></th><th>unobserved emitter power</th></tr>\n";
  for (const auto& [value, object] : rows) {
    h << "<tr><td>" << html_escape(object) << "</td><td>" << value << "</td><td>"
      << (value > threshold ? "<b>unexplained</b>" : "") << "</td><td>";
    auto it = result.metrics.find(power + object);
    if (it != result.metrics.end()) h << it->second;
    h << "</td></tr>\n";
  }
  h << "</table>\n";
}

// The parameter fit's own account (graph output fit_report, the final pass's report): which objects
// the held-out guard set back and the warnings that name an object (albedo outside [0, 1], moves
// beyond the candidates' spread and where the spread limit held them).
void write_fit_section(std::ostringstream& h, const RunResult& result) {
  auto it = result.outputs.find("fit_report");
  if (it == result.outputs.end()) return;
  auto report = std::dynamic_pointer_cast<const Json>(it->second);
  if (!report || !report->value.is_object()) return;
  const nlohmann::json& r = report->value;
  auto metric = [&](const std::string& k) {
    const std::optional<double> v = find_metric(result, "fit." + k);
    return v ? std::to_string(int(*v)) : std::string("–");
  };
  h << "<h2>Parameter fit: what it kept and what it warns about</h2><p>Objects set back to the fused "
       "values by the held-out guard: "
    << metric("reverted_objects") << " whole, " << metric("reverted_roughness") << " roughness; held to the "
    << "candidates' spread: " << metric("spread_limited_roughness") << " roughness, "
    << metric("spread_limited_metallic") << " metallic (node <code>fit</code>; the whole report: fit_report.json).</p>\n";
  const auto warnings = r.value("warnings", nlohmann::json::array());
  if (warnings.empty()) {
    h << "<p>No warnings.</p>\n";
    return;
  }
  h << "<ul>\n";
  for (const auto& w : warnings) h << "<li>" << html_escape(w.is_string() ? w.get<std::string>() : w.dump()) << "</li>\n";
  h << "</ul>\n";
}

// The per-cell albedo refinements (nodes of type ipt.albedo_refine, graphs/iif.json's refine_coarse
// and refine): whether each ran, and if not why (it passes the fit's materials through where an
// emitter's LDR pixels clip, docs/method.md §8.5); cells changed and objects its guard set back.
void write_refine_section(std::ostringstream& h, const RunResult& result) {
  std::vector<const NodeRecord*> nodes;
  for (const auto& n : result.nodes)
    if (n.type == "ipt.albedo_refine") nodes.push_back(&n);
  if (nodes.empty()) return;
  h << "<h2>Per-cell albedo refinement</h2><p>After the fit, one albedo correction per surface cell under the "
       "fitted lighting, kept per object only where it lowers the held-out views' error; it runs only where the "
       "lights are measured (an emitter whose LDR pixels clip, unless exposure brackets read it, or that no view "
       "sees is known only through the albedo this stage corrects).</p>\n<table><tr><th>node</th><th>status</th><th>cells changed</th><th>objects set back</th></tr>\n";
  for (const NodeRecord* n : nodes) {
    auto metric = [&](const char* k) {
      const std::optional<double> v = find_metric(result, n->id + "." + k);
      return v ? std::to_string(int64_t(*v)) : std::string("–");
    };
    h << "<tr><td>" << html_escape(n->id) << "</td><td class='" << to_string(n->status) << "'>" << to_string(n->status)
      << (n->reason.empty() ? "" : ": " + html_escape(n->reason)) << "</td><td>" << metric("cells_changed")
      << "</td><td>" << metric("reverted_objects") << "</td></tr>\n";
  }
  h << "</table>\n";
}

void write_report_html(const fs::path& out, const fs::path& scene_dir, const RunResult& result) {
  fs::create_directories(out / "report");
  auto fused = result.outputs.count("fused_maps_data")
                   ? std::dynamic_pointer_cast<const MaterialMaps>(result.outputs.at("fused_maps_data"))
                   : nullptr;
  auto final_maps = result.outputs.count("final_maps_data")
                        ? std::dynamic_pointer_cast<const MaterialMaps>(result.outputs.at("final_maps_data"))
                        : nullptr;
  std::vector<std::string> views;
  for (const auto& e : fs::directory_iterator(scene_dir / "train/Image"))
    if (e.path().extension() == ".png" || e.path().extension() == ".exr") views.push_back(e.path().stem().string());
  std::sort(views.begin(), views.end());
  std::string prior_root;
  if (fs::exists(scene_dir / "1_single_view_prediction"))
    for (const auto& e : fs::directory_iterator(scene_dir / "1_single_view_prediction"))
      if (e.is_directory()) prior_root = e.path().string();

  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset='utf-8'><title>iif demo report</title><style>"
       "body{font-family:sans-serif;margin:2em;max-width:1400px}img{image-rendering:pixelated;max-width:100%}"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
       "th{background:#eee}td:first-child{text-align:left}.failed{color:#b00;font-weight:bold}"
       ".cancelled{color:#888}</style></head><body>\n";
  h << "<h1>iif demo: Intrinsic Image Fusion on the synthetic demo scene</h1>\n";
  h << "<p>Scene: <code>" << html_escape(scene_dir.string()) << "</code>. Total run time "
    << result.seconds << " s. Files written beside this page: reconstruction.json, scene.glb, maps/, "
    << "rerender/, relight/, compare/.</p>\n";

  // A failed run still writes this page: what failed, what it cancelled, what is missing.
  if (!result.failures.empty() || !result.cancelled.empty()) {
    h << "<h2 class='failed'>" << (result.failures.empty() ? "Run cancelled" : "Failures") << "</h2><ul>\n";
    for (const auto& f : result.failures)
      h << "<li class='failed'>node <code>" << html_escape(f.node) << "</code> (" << html_escape(f.type)
        << "): " << html_escape(f.message) << "</li>\n";
    h << "</ul>\n";
    if (!result.cancelled.empty()) {
      h << "<p>Cancelled nodes:</p><ul>\n";
      for (const auto& c : result.cancelled)
        h << "<li class='cancelled'><code>" << html_escape(c.node) << "</code> (" << html_escape(c.type)
          << "): " << html_escape(c.reason) << "</li>\n";
      h << "</ul>\n";
    }
    if (!result.missing_outputs.empty()) {
      h << "<p>Outputs not produced (their sections below are empty):</p><ul>\n";
      for (const auto& [name, why] : result.missing_outputs)
        h << "<li><code>" << html_escape(name) << "</code>: " << html_escape(why) << "</li>\n";
      h << "</ul>\n";
    }
  }

  // Material panels for a few views: rows albedo / roughness / metallic; columns input (or its
  // LDR image), raw candidate 0, fused, final, ground truth.
  h << "<h2>Materials</h2><p>Columns: input view | raw candidate 0 | fused (stage 4) | final (after the "
       "parameter fit and, where it ran, the per-cell refinement) | ground truth. Rows: albedo, roughness, metallic. Values are shown with gamma "
       "2.2.</p>\n";
  for (size_t k = 0; k < views.size() && k < 32; k += std::max<size_t>(1, views.size() / 4)) {
    const std::string& v = views[k];
    Image input = try_read(scene_dir / "train/Image" / (v + ".png"));
    if (input.empty()) input = try_read(scene_dir / "train/Image" / (v + ".exr"));
    std::string stem = v.substr(0, v.find('_'));
    std::vector<std::vector<Image>> rows(3);
    const char* mod[3] = {"albedo", "roughness", "metallic"};
    const char* gtf[3] = {"BaseCol", "Roughness", "Metallic"};
    for (int m = 0; m < 3; ++m) {
      rows[m].push_back(m == 0 ? input : Image());
      Image cand = prior_root.empty() ? Image() : try_read(fs::path(prior_root) / mod[m] / (stem + "_0001_000.png"));
      if (m > 0 && cand.channels > 1) {  // roughness / metallic use channel 0
        Image c1(cand.width, cand.height, 1);
        for (size_t i = 0; i < cand.pixels(); ++i) c1.data[i] = cand.data[i * cand.channels];
        cand = c1;
      }
      rows[m].push_back(m == 0 ? display(cand) : cand);
      for (auto maps : {fused, final_maps}) {
        Image im;
        if (maps && k < maps->views.size()) {
          const auto& vm = maps->views[k];
          im = m == 0 ? display(vm.albedo) : (m == 1 ? vm.roughness : vm.metallic);
        }
        rows[m].push_back(im);
      }
      Image gt = try_read(scene_dir / "train" / gtf[m] / (v + ".exr"));
      rows[m].push_back(m == 0 ? display(gt) : gt);
    }
    std::string name = "report/materials_" + v + ".png";
    write_image(out / name, grid(rows));
    h << "<h3>view " << html_escape(v) << "</h3><img src='" << name << "'>\n";
  }

  // `output`: the graph output that writes the folder; when this run did not produce it, files
  // there are from an earlier run and are not shown.
  auto image_row = [&](const std::string& title, const fs::path& folder, const std::string& output,
                       const std::string& note) {
    if (auto it = result.missing_outputs.find(output); it != result.missing_outputs.end()) {
      h << "<h2>" << title << "</h2><p class='cancelled'>Not produced in this run: " << html_escape(it->second)
        << ".</p>\n";
      return;
    }
    std::error_code ec;
    if (!fs::exists(out / folder, ec)) return;
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(out / folder))
      if (e.path().extension() == ".png") files.push_back((folder / e.path().filename()).string());
    std::sort(files.begin(), files.end());
    h << "<h2>" << title << "</h2><p>" << note << "</p>\n";
    for (const auto& f : files) h << "<img src='" << html_escape(f) << "' title='" << html_escape(f) << "'> ";
    h << "\n";
  };
  image_row("Re-rendered training views", "rerender", "renders",
            "Path-traced with the final materials, solved emitters and fitted camera response (compare "
            "with the input views above).");
  image_row("Relit", "relight/ours", "relit",
            "Edited lighting (graphs/iif.json, node relight): the brightest solved emitter off, the "
            "others doubled, a warm point light added.");
  image_row("Evaluation side by side", "compare", "eval_images", "input | raw candidate | ours | ground truth | error.");

  write_lighting_section(h, result);
  write_fit_section(h, result);
  write_refine_section(h, result);
  h << "<h2>Metrics</h2><table><tr><th>metric</th><th>value</th></tr>\n";
  for (const auto& [name, value] : result.metrics) h << "<tr><td>" << html_escape(name) << "</td><td>" << value << "</td></tr>\n";
  h << "</table>\n<h2>Time per node</h2><table><tr><th>node</th><th>type</th><th>status</th><th>seconds "
       "(this run)</th><th>seconds (compute)</th><th>peak RSS MiB</th></tr>\n";
  for (const auto& n : result.nodes)
    h << "<tr><td>" << html_escape(n.id) << "</td><td>" << html_escape(n.type) << "</td><td class='"
      << to_string(n.status) << "'>" << to_string(n.status) << (n.reason.empty() ? "" : ": " + html_escape(n.reason))
      << "</td><td>" << n.seconds << "</td><td>"
      << n.compute_seconds << "</td><td>" << n.peak_rss_bytes / (1024 * 1024) << "</td></tr>\n";
  h << "</table></body></html>\n";
  std::ofstream(out / "report.html") << h.str();
}

int demo_main(const std::vector<std::string>& argv) {
  auto p = parse_args(argv, {"--fast", "--quiet", "--fail-fast"}, {"--out", "--cache", "--scene", "--threads", "--set"});
  if (!p.positionals.empty()) throw UsageError("unexpected argument '" + p.positionals[0] + "'");
  bool fast = p.has("--fast");
  fs::path out = fs::absolute(p.value("--out").value_or("iif-demo"));
  fs::path cache = p.value("--cache") ? fs::path(*p.value("--cache")) : default_cache_dir();
  std::string preset = fast ? "tiny" : "demo";
  fs::path scene = p.value("--scene") ? fs::path(*p.value("--scene")) : cache / "scenes" / (preset + "-seed0-g" + std::to_string(synth::kGeneratorVersion));
  scene = fs::absolute(scene);

  if (!fs::exists(scene / "scene.obj") || !fs::exists(scene / "train/transforms.json")) {
    std::printf("making the %s scene in %s (once; later demos reuse it)\n", preset.c_str(), scene.string().c_str());
    std::fflush(stdout);
    bool tty = ::isatty(STDERR_FILENO) != 0;
    synth::make_scene(preset, scene, 0, [tty](double f, const std::string& msg) {
      if (tty) std::fprintf(stderr, "\r  %3d%% %s          ", int(f * 100), msg.c_str());
    });
    if (tty) std::fprintf(stderr, "\n");
  }

  RunArgs run;
  run.graph = find_graphs_dir() / "iif.json";
  run.sets = {"scene=" + scene.string()};
  // The demo's own scene may also hold candidate versions made later for ablations (`ideal`);
  // it fuses the simulated ones it was made with. A user's --scene gets the graph's "auto".
  if (!p.value("--scene")) run.sets.push_back("candidates.version=simulated");
  if (fast) {
    // Tiny scene and smaller budgets: a smoke run of the whole pipeline in seconds.
    // "*lighting.spp" is both lighting passes (crf_lighting and lighting).
    for (const char* s : {"fuse.epochs=2", "*lighting.spp=32", "render_eval.spp=8", "relight.spp=16",
                          "export_gltf.texel_budget=65536"})
      run.sets.push_back(s);
  } else {
    // The demo scene has ~1/67 of a published scene's training rays: distribution matching uses
    // the budget scaled to it (docs/fusion-training.md, "demo set"), not the published defaults.
    // The one copy of that set is graphs/sets/demo.json; the sweeps that compare against the
    // demo read the same file.
    run.set_files.push_back(find_graphs_dir() / "sets/demo.json");
  }
  for (const auto& s : p.values("--set")) run.sets.push_back(s);
  run.out = out;
  run.cache = cache;
  run.report = out / "report.json";
  run.quiet = p.has("--quiet");
  run.fail_fast = p.has("--fail-fast");
  if (auto t = p.value("--threads")) run.threads = parse_int("--threads", *t);
  fs::create_directories(out);
  RunResult result;
  int code = run_graph_file(run, &result);
  if (code != kExitOk && code != kExitFailed) return code;  // the graph did not run
  // Exit code 1: the graph ran and something failed; the page shows what did and what did not.
  try {
    write_report_html(out, scene, result);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: writing report.html: %s\n", e.what());
    return kExitFailed;
  }
  std::printf("report: %s\n", (out / "report.html").string().c_str());
  return code;
}

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("demo", "make the demo scene, run graphs/iif.json, write report.html",
                "usage: iif demo [--out DIR] [--cache DIR] [--scene DIR] [--fast] [--set KEY=VALUE]... [--threads N]\n"
                "                [--fail-fast]\n"
                "  Makes the synthetic demo scene (once, under the cache folder's scenes/), runs the whole\n"
                "  method (graphs/iif.json) on it and writes the outputs and report.html to --out\n"
                "  (default ./iif-demo). --fast uses the tiny scene and small budgets (a smoke run).\n"
                "  --set is passed to the graph like `iif run --set`. A failing node cancels only what\n"
                "  needs its outputs (report.html lists it; exit code 1); --fail-fast stops at the first.\n",
                iif::cli::demo_main);

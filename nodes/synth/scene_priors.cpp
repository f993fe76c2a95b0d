#include "synth/scene_priors.h"

#include <tbb/parallel_for.h>

#include <cstdio>
#include <stdexcept>

#include "core/image_io.h"
#include "synth/calibration.h"
#include "synth/prior_hard.h"

namespace iif::synth {
namespace fs = std::filesystem;

namespace {

std::string view_name(int v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%03d_0001", v);
  return buf;
}

Image channel0(const Image& im) {
  Image out(im.width, im.height, 1);
  for (size_t i = 0; i < out.pixels(); ++i) out.data[i] = im.data[i * size_t(im.channels)];
  return out;
}

}  // namespace

std::vector<PriorCandidate> simulate_view_priors(const ViewPriorTruth& t, const PriorSimOptions& options) {
  if (!t.hdr || !t.albedo || !t.roughness || !t.metallic || !t.ids)
    throw std::invalid_argument("simulate_view_priors: hdr, albedo, roughness, metallic and ids are required");
  Image shading = shading_from_hdr(*t.hdr, *t.albedo, t.emitter, t.ids, 2);
  PriorViewInput in;
  in.view_index = t.view;
  in.albedo = t.albedo;
  in.roughness = t.roughness;
  in.metallic = t.metallic;
  in.shading = &shading;
  in.object_index = t.ids;
  // The light's colour is computed only when it is baked (the easy rung never reads it).
  Image chroma;
  if (options.colour_shading > 0) {
    chroma = shading_chroma_from_hdr(*t.hdr, *t.albedo, t.emitter, t.ids, 2);
    in.shading_chroma = &chroma;
  }
  return simulate_priors(in, options);
}

ViewPriorScores write_view_priors(const ViewPriorTruth& t, const PriorSimOptions& options,
                                  const std::string& prior_root, FileSink& sink) {
  std::vector<PriorCandidate> cands = simulate_view_priors(t, options);
  const int K = int(cands.size());
  std::vector<std::vector<unsigned char>> encoded(size_t(K) * 3);
  std::vector<double> psnr(static_cast<size_t>(K));
  tbb::parallel_for(0, K, [&](int k) {
    encoded[size_t(k) * 3 + 0] = encode_png_u8(cands[size_t(k)].albedo);
    encoded[size_t(k) * 3 + 1] = encode_png_u8(cands[size_t(k)].roughness);
    encoded[size_t(k) * 3 + 2] = encode_png_u8(cands[size_t(k)].metallic);
    psnr[size_t(k)] = psnr8(to_float(cands[size_t(k)].albedo), *t.albedo);
  });
  ViewPriorScores s;
  s.candidate0_psnr = psnr[0];
  s.candidate0_affine_psnr = psnr8(fit_affine_per_object(to_float(cands[0].albedo), *t.albedo, *t.ids), *t.albedo);
  for (double p : psnr) s.candidate_mean_psnr += p / K;
  const std::string name = view_name(t.view);
  char suffix[32];
  for (int k = 0; k < K; ++k) {
    std::snprintf(suffix, sizeof suffix, "_%03d.png", k);
    sink.bytes(prior_root + "albedo/" + name + suffix, std::move(encoded[size_t(k) * 3 + 0]));
    sink.bytes(prior_root + "roughness/" + name + suffix, std::move(encoded[size_t(k) * 3 + 1]));
    sink.bytes(prior_root + "metallic/" + name + suffix, std::move(encoded[size_t(k) * 3 + 2]));
  }
  return s;
}

ViewPriorTruth ViewTruthFiles::view(int v) const {
  ViewPriorTruth t;
  t.view = v;
  t.hdr = &hdr;
  t.albedo = &albedo;
  t.roughness = &roughness;
  t.metallic = &metallic;
  t.ids = &ids;
  t.emitter = &emitter;
  return t;
}

bool has_view_truth(const fs::path& dir, int v) { return fs::exists(dir / "train/BaseCol" / (view_name(v) + ".exr")); }

ViewTruthFiles read_view_truth(const fs::path& dir, int v) {
  const std::string name = view_name(v);
  auto need = [&](const fs::path& p) {
    if (!fs::exists(p)) throw std::runtime_error(p.string() + ": missing (the scene's ground truth is required)");
    return read_image(p);
  };
  ViewTruthFiles f;
  f.albedo = need(dir / "train/BaseCol" / (name + ".exr"));
  f.roughness = channel0(need(dir / "train/Roughness" / (name + ".exr")));
  f.metallic = channel0(need(dir / "train/Metallic" / (name + ".exr")));
  Image id3 = need(dir / "train/IndexMA" / (name + ".exr"));
  Image emit = need(dir / "train/Emit" / (name + ".exr"));
  fs::path hdr = dir / "train/ImageHDR" / (name + ".exr");
  if (!fs::exists(hdr)) hdr = dir / "train/Image" / (name + ".exr");
  f.hdr = need(hdr);
  if (f.albedo.channels < 3 || !f.hdr.same_size(f.albedo) || !f.roughness.same_size(f.albedo) ||
      !id3.same_size(f.albedo) || !emit.same_size(f.albedo))
    throw std::runtime_error(dir.string() + ": view " + name + " has ground-truth maps of different sizes");
  f.ids.resize(f.albedo.pixels());
  f.emitter.resize(f.albedo.pixels());
  for (size_t i = 0; i < f.albedo.pixels(); ++i) {
    f.ids[i] = int32_t(std::lround(id3.data[i * size_t(id3.channels)]));
    const float* e = &emit.data[i * size_t(emit.channels)];
    f.emitter[i] = std::max(e[0], emit.channels >= 3 ? std::max(e[1], e[2]) : e[0]) > 0;
  }
  return f;
}

nlohmann::json ScenePriorsReport::to_json() const {
  return {{"views", views},
          {"K", K},
          {"candidate0_psnr", candidate0_psnr},
          {"candidate0_affine_psnr", candidate0_affine_psnr},
          {"candidate_mean_psnr", candidate_mean_psnr}};
}

nlohmann::json prior_options_json(const PriorSimOptions& options) {
  PriorSimOptions o = options;
  nlohmann::json j = {{"K", o.K}, {"seed", o.seed}};
  for (const PriorOptionField& f : prior_option_fields(o)) {
    if (f.f) j[f.name] = *f.f;
    else j[f.name] = *f.i;
  }
  return j;
}

ScenePriorsReport write_scene_priors(const fs::path& scene_dir, const std::string& version,
                                     const PriorSimOptions& options,
                                     const std::function<void(double, const std::string&)>& progress,
                                     const std::string& under) {
  const fs::path under_path(under);
  bool under_ok = !under_path.is_absolute();
  for (const fs::path& part : under_path) under_ok = under_ok && part != "..";
  if (!under_ok) throw std::invalid_argument("prior folder '" + under + "': expected a relative folder inside the scene");
  if (version.empty() || version == "." || version == ".." || version.find('/') != std::string::npos ||
      version.find('\\') != std::string::npos)
    throw std::invalid_argument("prior version '" + version + "': expected a plain folder name");
  if (!has_view_truth(scene_dir, 0))
    throw std::runtime_error(scene_dir.string() + ": no train/BaseCol/000_0001.exr (a scene with ground truth is required)");
  int views = 0;
  while (has_view_truth(scene_dir, views)) ++views;
  FolderSink sink(scene_dir);
  std::string root = "1_single_view_prediction/" + version + "/";
  if (!under_path.empty()) root = (under_path / root).generic_string();
  ScenePriorsReport rep;
  rep.views = views;
  rep.K = options.K;
  for (int v = 0; v < views; ++v) {
    if (progress) progress(double(v) / views, "view " + std::to_string(v + 1) + "/" + std::to_string(views));
    ViewTruthFiles f = read_view_truth(scene_dir, v);
    ViewPriorScores s = write_view_priors(f.view(v), options, root, sink);
    rep.candidate0_psnr += s.candidate0_psnr / views;
    rep.candidate0_affine_psnr += s.candidate0_affine_psnr / views;
    rep.candidate_mean_psnr += s.candidate_mean_psnr / views;
  }
  nlohmann::json meta = {{"options", prior_options_json(options)}, {"calibration", rep.to_json()},
                         {"source", "iif scene priors (synth::write_scene_priors) from the scene's ground truth"}};
  std::string text = meta.dump(2) + "\n";
  sink.bytes(root + "prior_options.json", {text.begin(), text.end()});
  if (progress) progress(1.0, "done");
  return rep;
}

}  // namespace iif::synth

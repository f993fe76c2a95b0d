#include "synth/dataset.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "core/image_io.h"
#include "core/rng.h"
#include "io/npy.h"
#include "render/gbuffer.h"
#include "render/path_tracer.h"
#include "render/ray_scene.h"
#include "synth/calibration.h"
#include "synth/cameras.h"
#include "synth/scene_priors.h"
#include "synth/truth.h"

namespace iif::synth {
namespace fs = std::filesystem;

// --- sinks ----------------------------------------------------------------------------------

void FolderSink::bytes(const std::string& rel, std::vector<unsigned char> data) {
  fs::path p = root_ / rel;
  fs::create_directories(p.parent_path());
  fs::path tmp = p;
  tmp += ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw std::runtime_error(p.string() + ": cannot open for writing");
    f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
    if (!f) throw std::runtime_error(p.string() + ": write failed");
  }
  fs::rename(tmp, p);
}
void FolderSink::image(const std::string& rel, const Image& im) { write_image(root_ / rel, im); }
void FolderSink::image_u8(const std::string& rel, const ImageU8& im) { write_image_u8(root_ / rel, im); }

void MemorySink::bytes(const std::string& rel, std::vector<unsigned char> data) {
  files.push_back({rel, std::move(data)});
}
void MemorySink::image(const std::string& rel, const Image& im) {
  bool exr = rel.size() > 4 && rel.substr(rel.size() - 4) == ".exr";
  files.push_back({rel, exr ? encode_exr(im) : encode_png(im)});
}
void MemorySink::image_u8(const std::string& rel, const ImageU8& im) { files.push_back({rel, encode_png_u8(im)}); }

// --- layout pieces --------------------------------------------------------------------------

Crf synthetic_crf() {
  CrfTable t;
  const float g[3] = {2.0f, 2.2f, 2.4f}, s = 0.35f;
  for (int c = 0; c < 3; ++c) {
    t.curve[c].resize(1024);
    for (int i = 0; i < 1024; ++i) {
      float x = std::pow(float(i) / 1023.0f, 1.0f / g[c]);
      t.curve[c][i] = (1 + s) * x / (1 + s * x);
    }
  }
  return Crf(t);
}

Mat4 fipt_transform(const Camera& camera) {
  Mat4 m = camera.c2w;
  for (int r = 0; r < 4; ++r) {
    m(r, 0) = -m(r, 0);
    m(r, 1) = -m(r, 1);
  }
  return m;
}

std::string write_obj(const Mesh& mesh) {
  // Per object: `o <name>`, the vertices its triangles use, then its faces (indices are
  // global and 1-based). Every reader agrees on this form.
  std::vector<std::vector<uint32_t>> tris(mesh.num_objects());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) tris[size_t(mesh.object_id[t])].push_back(uint32_t(t));
  std::string out = "# iif synthetic room: one object per `o` group; object id = group order\n";
  std::vector<int64_t> remap(mesh.positions.size(), -1);
  int64_t next = 1;
  char buf[128];
  for (size_t o = 0; o < mesh.num_objects(); ++o) {
    out += "o " + mesh.object_names[o] + "\n";
    for (uint32_t t : tris[o])
      for (uint32_t v : mesh.triangles[t])
        if (remap[v] < 0) {
          remap[v] = next++;
          const Vec3f& p = mesh.positions[v];
          std::snprintf(buf, sizeof buf, "v %.6f %.6f %.6f\n", p.x, p.y, p.z);
          out += buf;
        }
    for (uint32_t t : tris[o]) {
      const auto& tri = mesh.triangles[t];
      std::snprintf(buf, sizeof buf, "f %lld %lld %lld\n", (long long)remap[tri[0]], (long long)remap[tri[1]],
                    (long long)remap[tri[2]]);
      out += buf;
    }
  }
  return out;
}

nlohmann::json DatasetReport::to_json() const {
  nlohmann::json j = {{"views", views},
          {"objects", objects},
          {"width", width},
          {"height", height},
          {"spp", spp},
          {"gt_spp", gt_spp},
          {"gt_pattern", gt_pattern},
          {"generator_version", kGeneratorVersion},
          {"views_per_object", views_per_object},
          {"min_views_per_object", min_views_per_object},
          {"emitter_saturated_fraction", emitter_saturated_fraction},
          {"well_exposed_fraction", well_exposed_fraction},
          {"candidate0_psnr", candidate0_psnr},
          {"candidate0_affine_psnr", candidate0_affine_psnr},
          {"candidate_mean_psnr", candidate_mean_psnr},
          {"seconds_render", seconds_render},
          {"seconds_truth", seconds_truth},
          {"seconds_priors", seconds_priors},
          {"seconds_total", seconds_total}};
  if (!warnings.empty()) j["warnings"] = warnings;
  return j;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<unsigned char> to_bytes(const std::string& s) { return {s.begin(), s.end()}; }

std::string view_name(int v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%03d_0001", v);
  return buf;
}

Image grey3(const Image& one) {
  Image out(one.width, one.height, 3);
  for (size_t i = 0; i < one.pixels(); ++i) out.data[3 * i] = out.data[3 * i + 1] = out.data[3 * i + 2] = one.data[i];
  return out;
}

Image id_image(const std::vector<int32_t>& ids, int W, int H) {
  Image out(W, H, 3);
  for (size_t i = 0; i < ids.size(); ++i) out.data[3 * i] = out.data[3 * i + 1] = out.data[3 * i + 2] = float(ids[i]);
  return out;
}

float choose_exposure(const Image& hdr, const std::vector<uint8_t>& emitter, float percentile, float target) {
  std::vector<float> lum;
  lum.reserve(hdr.pixels());
  for (int y = 0; y < hdr.height; ++y)
    for (int x = 0; x < hdr.width; ++x)
      if (!emitter[size_t(y) * hdr.width + x]) lum.push_back(luminance(rgb_at(hdr, x, y)));
  if (lum.empty()) return 1.0f;
  size_t k = std::min(lum.size() - 1, size_t(percentile * float(lum.size())));
  std::nth_element(lum.begin(), lum.begin() + k, lum.end());
  return lum[k] > 1e-6f ? target / lum[k] : 1.0f;
}

}  // namespace

DatasetReport generate_dataset(const DatasetOptions& opt, FileSink& sink) {
  const auto t_start = Clock::now();
  RoomPreset P = opt.preset;
  if (opt.spp > 0) P.spp = opt.spp;
  if (opt.views > 0) P.views = opt.views;
  if (opt.input != "ldr" && opt.input != "hdr")
    throw std::invalid_argument("input must be 'ldr' or 'hdr', got '" + opt.input + "'");
  auto progress = [&](double f, const std::string& m) {
    if (opt.progress) opt.progress(f, m);
  };

  progress(0.0, "building the room");
  SynthRoom room = make_room(opt.seed);
  RayScene rays(room.mesh);
  const CameraPlacementOptions cpo = CameraPlacementOptions::for_preset(P);
  progress(0.01, "placing cameras");
  if (opt.cameras != "coverage" && opt.cameras != "orbit")
    throw std::invalid_argument("cameras must be 'coverage' or 'orbit', got '" + opt.cameras + "'");
  std::vector<Camera> cams =
      opt.cameras == "orbit" ? orbit_cameras(room, cpo) : place_cameras(room, rays, cpo, mix_seed(opt.seed, 1));
  if (int(cams.size()) < P.views)
    throw std::runtime_error("camera placement found only " + std::to_string(cams.size()) + " of " +
                             std::to_string(P.views) + " views");

  PathTracer tracer(rays, *room.materials, room.emitters);
  const Crf crf = synthetic_crf();
  const size_t n_obj = room.objects.size();

  DatasetReport rep;
  rep.views = P.views;
  rep.objects = int(n_obj);
  rep.width = P.width;
  rep.height = P.height;
  rep.spp = P.spp;
  rep.gt_spp = P.gt_spp;
  rep.gt_pattern = to_string(P.gt_pattern);
  rep.views_per_object.assign(n_obj, 0);
  if (opt.input == "ldr" && P.spp < kMinLdrSpp) {
    // The camera response and the 8-bit clip of a noisy pixel estimate are biased low (Jensen):
    // the demo room's well-exposed pixels read 12 % darker at 4 spp than at 256, 5 % at 16, and
    // at 4 spp the lighting solve loses two of the three lights (docs/synthetic-data.md).
    rep.warnings.push_back("LDR images from " + std::to_string(P.spp) + " path-traced samples per pixel (< " +
                           std::to_string(kMinLdrSpp) +
                           "): the response applied to that much Monte-Carlo noise makes them read darker than "
                           "the scene (4 spp: 12 % on the demo), and the lighting solve under-lights or loses "
                           "emitters; use more samples, or --input hdr");
  }

  sink.bytes("scene.obj", to_bytes(write_obj(room.mesh)));

  std::vector<float> exposures;
  std::string object_lines;
  nlohmann::json frames = nlohmann::json::array();
  const std::string ldr_dir = opt.input == "ldr" ? "train/Image/" : "train/ImageLDR/";
  const std::string hdr_dir = opt.input == "hdr" ? "train/Image/" : "train/ImageHDR/";
  const std::string prior_root = "1_single_view_prediction/" + opt.prior_version + "/";
  int64_t emitter_px = 0, emitter_sat = 0, room_px = 0, room_ok = 0;
  double psnr0 = 0, psnr0_affine = 0, psnr_all = 0;

  for (int v = 0; v < P.views; ++v) {
    if (opt.cancelled && opt.cancelled()) throw std::runtime_error("cancelled");
    const Camera& cam = cams[size_t(v)];
    const std::string name = view_name(v);
    const double f0 = 0.02 + 0.98 * double(v) / P.views, df = 0.98 / P.views;

    progress(f0, "view " + std::to_string(v + 1) + "/" + std::to_string(P.views) + ": ground truth");
    auto t0 = Clock::now();
    ViewTruthMaps truth = render_truth(room, rays, cam, P.gt_spp, P.gt_pattern, mix_seed(opt.seed, 2, uint64_t(v)));
    rep.seconds_truth += since(t0);

    progress(f0 + 0.1 * df, "view " + std::to_string(v + 1) + "/" + std::to_string(P.views) + ": path tracing " +
                                std::to_string(P.spp) + " spp");
    t0 = Clock::now();
    PathTracerOptions po;
    po.spp = P.spp;
    po.max_depth = P.max_depth;
    po.seed = mix_seed(opt.seed, 3);
    po.clamp_radiance = P.clamp_radiance;
    Image hdr = tracer.render(cam, po, v);
    rep.seconds_render += since(t0);

    // Exposure and LDR through the known response.
    Pcg32 jitter_rng(mix_seed(opt.seed, 4, uint64_t(v)));
    float lj = std::log(std::max(opt.exposure_jitter, 1.0f));
    float exposure = choose_exposure(hdr, truth.emitter, opt.exposure_percentile, opt.exposure_target) *
                     std::exp(lj * (2 * jitter_rng.uniform() - 1));
    exposures.push_back(exposure);
    Image ldr_f = synthesize_ldr(hdr, exposure, crf);
    ImageU8 ldr(P.width, P.height, 3);
    for (size_t i = 0; i < ldr_f.data.size(); ++i) ldr.data[i] = quantize8(ldr_f.data[i]);
    for (size_t i = 0; i < truth.ids.size(); ++i) {
      const uint8_t* px = &ldr.data[3 * i];
      if (truth.emitter[i]) {
        ++emitter_px;
        emitter_sat += std::max({px[0], px[1], px[2]}) >= 252;
      } else {
        ++room_px;
        float l = luminance(Vec3f(px[0], px[1], px[2]) / 255.0f);
        room_ok += l >= 0.05f && l <= 0.95f;
      }
    }

    // Coverage at full resolution.
    std::vector<int64_t> count(n_obj, 0);
    for (int32_t id : truth.ids)
      if (id >= 0) ++count[size_t(id)];
    std::string line;
    for (size_t o = 0; o < n_obj; ++o) {
      if (count[o] > 0) {
        if (!line.empty()) line += ' ';
        line += std::to_string(o);
      }
      if (double(count[o]) >= 0.002 * P.width * P.height) ++rep.views_per_object[o];
    }
    object_lines += line + "\n";

    sink.image_u8(ldr_dir + name + ".png", ldr);
    sink.image(hdr_dir + name + ".exr", hdr);
    sink.image("train/BaseCol/" + name + ".exr", truth.albedo);
    sink.image("train/Roughness/" + name + ".exr", grey3(truth.roughness));
    sink.image("train/Metallic/" + name + ".exr", grey3(truth.metallic));
    sink.image("train/Emit/" + name + ".exr", truth.emission);
    sink.image("train/IndexMA/" + name + ".exr", id_image(truth.ids, P.width, P.height));

    Mat4 m = fipt_transform(cam);
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    frames.push_back({{"file_path", "Image/" + name}, {"transform_matrix", rows}});

    if (opt.write_priors) {
      progress(f0 + 0.9 * df, "view " + std::to_string(v + 1) + "/" + std::to_string(P.views) + ": priors");
      t0 = Clock::now();
      ViewPriorTruth pt;
      pt.view = v;
      pt.hdr = &hdr;
      pt.albedo = &truth.albedo;
      pt.roughness = &truth.roughness;
      pt.metallic = &truth.metallic;
      pt.ids = &truth.ids;
      pt.emitter = &truth.emitter;
      ViewPriorScores scores = write_view_priors(pt, opt.priors, prior_root, sink);
      psnr0 += scores.candidate0_psnr;
      psnr0_affine += scores.candidate0_affine_psnr;
      psnr_all += scores.candidate_mean_psnr;
      rep.seconds_priors += since(t0);
    }
  }

  const Camera& c0 = cams[0];
  nlohmann::json transforms = {{"camera_angle_x", 2.0 * std::atan(0.5 * double(c0.width) / double(c0.fx))},
                               {"frames", frames}};
  sink.bytes("train/transforms.json", to_bytes(transforms.dump(2) + "\n"));
  sink.bytes("train/Image/cam/exposure.npy", npy::encode<float>({int64_t(exposures.size())}, exposures));
  CrfTable table = crf.table();
  std::vector<float> crf_flat;
  for (int c = 0; c < 3; ++c) crf_flat.insert(crf_flat.end(), table.curve[c].begin(), table.curve[c].end());
  sink.bytes("train/Image/cam/crf.npy", npy::encode<float>({3, int64_t(table.curve[0].size())}, crf_flat));
  sink.bytes("train/IndexMA/object_ids.txt", to_bytes(object_lines));
  // The true emitters in the format eval.emitters_file reads (docs/file-formats.md), so the
  // held-out protocol scores the lighting solve the same way on our scenes and on Cycles rooms.
  nlohmann::json true_emitters = nlohmann::json::array();
  for (size_t e = 0; e < room.emitters.triangles.size(); ++e) {
    const uint32_t t = room.emitters.triangles[e];
    const Vec3f le = room.emitters.radiance[e];
    true_emitters.push_back({{"triangle", t}, {"object", room.mesh.object_id[t]}, {"radiance", {le[0], le[1], le[2]}}});
  }
  sink.bytes("truth/emitters.json",
             to_bytes(nlohmann::json{{"format", "iif.emitters"}, {"version", 1}, {"emitters", true_emitters}}.dump(1) + "\n"));

  rep.min_views_per_object =
      rep.views_per_object.empty() ? 0 : *std::min_element(rep.views_per_object.begin(), rep.views_per_object.end());
  rep.emitter_saturated_fraction = emitter_px ? double(emitter_sat) / double(emitter_px) : 0.0;
  rep.well_exposed_fraction = room_px ? double(room_ok) / double(room_px) : 0.0;
  if (opt.write_priors) {
    rep.candidate0_psnr = psnr0 / P.views;
    rep.candidate0_affine_psnr = psnr0_affine / P.views;
    rep.candidate_mean_psnr = psnr_all / P.views;
  }
  rep.seconds_total = since(t_start);
  nlohmann::json meta = rep.to_json();
  for (const char* k : {"seconds_render", "seconds_truth", "seconds_priors", "seconds_total"}) meta.erase(k);  // deterministic file
  meta["preset"] = P.name;
  meta["seed"] = opt.seed;
  meta["input"] = opt.input;
  meta["object_names"] = room.mesh.object_names;
  sink.bytes("synth_report.json", to_bytes(meta.dump(2) + "\n"));
  progress(1.0, "done");
  return rep;
}

DatasetReport make_scene(const std::string& preset, const fs::path& out_dir, uint64_t seed,
                         std::function<void(double, const std::string&)> progress) {
  DatasetOptions opt;
  opt.preset = preset_by_name(preset);
  opt.seed = seed;
  opt.priors.seed = seed;
  opt.progress = std::move(progress);
  fs::create_directories(out_dir);
  FolderSink sink(out_dir);
  return generate_dataset(opt, sink);
}

}  // namespace iif::synth

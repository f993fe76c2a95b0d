#include "fusion/candidate_import.h"

#include <algorithm>
#include <array>
#include <stdexcept>

#include <tbb/parallel_for.h>

#include "core/image_io.h"

namespace iif {
namespace fs = std::filesystem;

namespace {

const char* const kChannelFolders[3] = {"albedo", "roughness", "metallic"};

// Bytes of one file at the view resolution, `channels` channels (1 or 3).
ImageU8 load_channels(const fs::path& file, int width, int height, int channels) {
  ImageU8 raw = read_image_u8(file);
  if (raw.channels < 1) throw std::runtime_error(file.string() + ": image has no channels");
  ImageU8 out(raw.width, raw.height, channels);
  for (size_t p = 0; p < raw.pixels(); ++p)
    for (int c = 0; c < channels; ++c)
      out.data[p * channels + c] = raw.data[p * raw.channels + std::min(c, raw.channels - 1)];
  if (out.width == width && out.height == height) return out;
  // Different resolution: resize in float and quantise back to the stored 8 bits.
  Image f(out.width, out.height, channels);
  for (size_t i = 0; i < out.data.size(); ++i) f.data[i] = out.data[i] / 255.0f;
  Image r = resize_bilinear(f, width, height);
  ImageU8 q(width, height, channels);
  for (size_t i = 0; i < r.data.size(); ++i) q.data[i] = quantize8(r.data[i]);
  return q;
}

}  // namespace

// The layouts in the field: our generator and FIPT-style scenes keep the predictions at the
// scene root, the published IIF pipeline writes them under train/.
const char* const kPredictionRoots[2] = {"1_single_view_prediction", "train/1_single_view_prediction"};

fs::path prediction_root(const fs::path& scene_dir) {
  std::vector<fs::path> found;
  for (const char* r : kPredictionRoots)
    if (fs::is_directory(scene_dir / r)) found.push_back(scene_dir / r);
  if (found.empty())
    throw std::runtime_error("no candidate folder: neither " + (scene_dir / kPredictionRoots[0]).string() + " nor " +
                             (scene_dir / kPredictionRoots[1]).string() +
                             " exists (expected <version>/{albedo,roughness,metallic}/ in one of them, or "
                             "--set candidates.path=DIR)");
  if (found.size() > 1)
    throw std::runtime_error("two candidate folders, " + found[0].string() + " and " + found[1].string() +
                             "; choose one with --set candidates.path=DIR (the folder that holds it)");
  return found.front();
}

fs::path candidate_folder(const fs::path& scene_dir, const std::string& version) {
  const fs::path base = prediction_root(scene_dir);
  if (version != "auto") {
    fs::path f = base / version;
    if (!fs::is_directory(f)) throw std::runtime_error("candidate version folder " + f.string() + " does not exist");
    return f;
  }
  // "auto" must not guess: an `ideal` folder (the truth as every candidate) beside the
  // simulated one would sort first and be fused without a word.
  std::vector<std::string> subs;
  for (const auto& e : fs::directory_iterator(base))
    if (e.is_directory()) subs.push_back(e.path().filename().string());
  if (subs.empty()) throw std::runtime_error("candidate folder " + base.string() + " has no version subfolder");
  if (subs.size() > 1) {
    std::sort(subs.begin(), subs.end());
    std::string list;
    for (const auto& n : subs) list += (list.empty() ? "" : ", ") + n;
    throw std::runtime_error("candidate folder " + base.string() + " holds " + std::to_string(subs.size()) +
                             " versions (" + list + "); version \"auto\" needs exactly one: choose with " +
                             "--set candidates.version=NAME");
  }
  return base / subs.front();
}

std::vector<fs::path> candidate_files(const fs::path& folder, const std::string& prefix, int K) {
  if (!fs::is_directory(folder)) throw std::runtime_error("candidate folder " + folder.string() + " does not exist");
  std::vector<fs::path> files;
  const std::string head = prefix + "_";
  for (const auto& e : fs::directory_iterator(folder)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.size() > head.size() + 4 && name.compare(0, head.size(), head) == 0 &&
        name.compare(name.size() - 4, 4, ".png") == 0)
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (int(files.size()) < K)
    throw std::runtime_error(folder.string() + ": view '" + prefix + "' has " + std::to_string(files.size()) +
                             " candidate files (" + head + "*.png), fewer than K = " + std::to_string(K));
  files.resize(K);
  return files;
}

std::shared_ptr<Candidates> import_candidates(const fs::path& scene_dir, const std::string& version,
                                              const std::vector<CandidateViewSpec>& views, int K) {
  if (K < 1) throw std::runtime_error("K must be >= 1, got " + std::to_string(K));
  const fs::path root = candidate_folder(scene_dir, version);
  auto out = std::make_shared<Candidates>();
  out->K = K;
  out->views.resize(views.size());
  // File lists first (serially) so that a missing file is reported before any decoding.
  std::vector<std::array<std::vector<fs::path>, 3>> files(views.size());
  for (size_t v = 0; v < views.size(); ++v)
    if (!views[v].skip)
      for (int g = 0; g < 3; ++g) files[v][g] = candidate_files(root / kChannelFolders[g], views[v].name, K);
  for (size_t v = 0; v < views.size(); ++v) {
    if (views[v].skip) continue;  // an empty entry: no candidates
    out->views[v].width = views[v].width;
    out->views[v].height = views[v].height;
    out->views[v].data.assign(size_t(K) * views[v].width * views[v].height * kCandidateChannels, 0);
  }

  tbb::parallel_for(size_t(0), views.size() * size_t(K), [&](size_t job) {
    const size_t v = job / K;
    const int k = int(job % K);
    if (views[v].skip) return;
    const int W = views[v].width, H = views[v].height;
    auto& pv = out->views[v];
    ImageU8 albedo = load_channels(files[v][0][k], W, H, 3);
    ImageU8 rough = load_channels(files[v][1][k], W, H, 1);
    ImageU8 metal = load_channels(files[v][2][k], W, H, 1);
    uint8_t* dst = &pv.data[size_t(k) * W * H * kCandidateChannels];
    for (size_t p = 0; p < size_t(W) * H; ++p) {
      dst[p * 5 + 0] = albedo.data[p * 3 + 0];
      dst[p * 5 + 1] = albedo.data[p * 3 + 1];
      dst[p * 5 + 2] = albedo.data[p * 3 + 2];
      dst[p * 5 + 3] = rough.data[p];
      dst[p * 5 + 4] = metal.data[p];
    }
  }, tbb::static_partitioner());
  return out;
}

Hash128 candidate_fingerprint(const fs::path& scene_dir, const std::string& version) {
  Hasher h;
  fs::path root;
  try {
    root = candidate_folder(scene_dir, version);
  } catch (const std::exception&) {
    return h.str("missing").str(scene_dir.string()).finish();  // the run reports the error itself
  }
  h.str(root.string());
  for (const char* g : kChannelFolders) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(root / g, ec))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    h.str(g).pod<uint64_t>(files.size());
    for (const auto& f : files) {
      h.str(f.filename().string()).pod<uint64_t>(fs::file_size(f, ec));
      h.pod<int64_t>(fs::last_write_time(f, ec).time_since_epoch().count());
    }
  }
  return h.finish();
}

}  // namespace iif

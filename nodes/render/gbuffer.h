// Per-view G-buffer: the first surface hit of pixel-centre or jittered sub-pixel rays.
// Compact layout (struct of arrays would be similar; 32 bytes per sample here).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "render/ray_scene.h"
#include "scene/scene.h"

namespace iif {

struct GSample {
  Vec3f position;
  Vec3f normal;        // shading normal, flipped to face the camera
  int32_t prim = -1;   // -1: the ray missed
  int32_t object = -1;
  bool valid() const { return prim >= 0; }
};

struct GBuffer {
  int width = 0, height = 0, spp = 1;  // samples of pixel (x, y) are at [(y*width + x)*spp, +spp)
  std::vector<GSample> samples;
  const GSample& at(int x, int y, int s = 0) const { return samples[(size_t(y) * width + x) * spp + s]; }
};

// Where the sub-pixel rays of a pixel go.
enum class SubpixelPattern : uint8_t {
  Centre,      // every sample through the pixel centre
  Uniform,     // independent uniform positions inside the pixel
  Stratified,  // spp = m * m: one uniform position inside each cell of an m x m grid (far less
               // Monte-Carlo error of the pixel average at textures and edges than Uniform)
};
// "centre", "uniform", "stratified"; throws std::invalid_argument naming the accepted values.
SubpixelPattern parse_subpixel_pattern(const std::string& name);
const char* to_string(SubpixelPattern pattern);
// m for spp = m * m (the side of the stratified grid); std::invalid_argument when spp is not a square.
int stratified_side(int spp);

// The samples of pixel row y, written to out[x * spp + s] (width * spp entries). Positions come
// from a PCG32 stream per pixel seeded by (seed, pixel), so the row does not depend on threads.
// Stratified needs a square spp (std::invalid_argument otherwise). This is the one sub-pixel
// sampler: G-buffers, on-the-fly evaluation renders and the synthetic ground truth use it.
void trace_gbuffer_row(const RayScene& rays, const Camera& camera, int y, int spp, SubpixelPattern pattern,
                       uint64_t seed, GSample* out);
// The same samples for pixels [x0, x1) of row y only, written to out[(x - x0) * spp + s]: a pixel's
// samples do not depend on which other pixels are traced with it.
void trace_gbuffer_span(const RayScene& rays, const Camera& camera, int y, int x0, int x1, int spp,
                        SubpixelPattern pattern, uint64_t seed, GSample* out);

GBuffer render_gbuffer(const RayScene& rays, const Camera& camera, int spp, SubpixelPattern pattern, uint64_t seed);

// The sub-pixel rays of an evaluation render (per-view material / emission maps). The default
// matches how the synthetic ground truth is rendered (stratified): 64 samples put the render's
// own Monte-Carlo error ~45 dB below the exact footprint average on the demo's pixel-scale
// textures (synth_truth_spp_bench).
struct SubpixelSampling {
  int spp = 64;
  SubpixelPattern pattern = SubpixelPattern::Stratified;
  uint64_t seed = 0;  // view v uses mix_seed(seed, v)
};

// Traces a view row by row in parallel and hands each row's samples (row[x * spp + s]) to
// `shade(y, row)`, which may run concurrently for different rows. Nothing is stored, so memory
// is one row per thread whatever spp: a stored G-buffer of the `large` preset at 64 spp would
// be 84 GB. Rows depend only on (seed, view, pixel), not on the thread count.
void trace_view_rows(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                     const std::function<void(int y, const GSample* row)>& shade);

// A set of pixels of an image (row-major, one byte per pixel: 1 = in the set).
struct PixelMask {
  int width = 0, height = 0;
  std::vector<uint8_t> on;
  PixelMask() = default;
  PixelMask(int w, int h) : width(w), height(h), on(size_t(w) * size_t(h), 0) {}
  size_t pixels() const;
};
// trace_view_rows over the pixels of `mask` only: shade(y, x0, x1, row) is called once per run of
// consecutive pixels [x0, x1) of row y in the mask, with row[(x - x0) * spp + s] the samples
// trace_view_rows gives those pixels. Rows without pixels are skipped.
void trace_view_runs(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                     const PixelMask& mask, const std::function<void(int y, int x0, int x1, const GSample* row)>& shade);
// Row y of a view with only the pixels x where on[x] is set traced, each into its slot of a whole
// row (out[x * spp + s], width * spp entries; the other slots are left as they are): the samples
// trace_view_rows gives those pixels. Returns whether any pixel was set. Call inside an FtzDazScope.
bool trace_view_row_masked(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                           int y, const uint8_t* on, GSample* out);
// spp == 1 and jitter == false: one ray through each pixel centre. Otherwise spp rays per pixel at
// uniformly jittered positions, seeded by (seed, view index, pixel). Object id from the mesh.
GBuffer render_gbuffer(const RayScene& rays, const Camera& camera, int spp, bool jitter, uint64_t seed);

// All views of a scene, as one engine value.
class GBuffers final : public TypedValue<GBuffers> {
 public:
  static constexpr const char* kTypeName = "GBuffers";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "per-view first-hit position, normal, triangle and object id";
  std::vector<GBuffer> views;
  void serialize(Writer& w) const override;
  static std::shared_ptr<const GBuffers> deserialize(Reader& r);
};

}  // namespace iif

#include "scene/colmap_export.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/image_io.h"

namespace fs = std::filesystem;

namespace iif::scene {

ColmapModel colmap_model_of(const Scene& s, const std::string& ext, size_t max_points) {
  ColmapModel m;
  for (size_t i = 0; i < s.views.size(); ++i) {
    const Camera& c = s.views[i].camera;
    const std::vector<double> params{c.fx, c.fy, c.cx, c.cy};
    uint32_t cam_id = 0;
    for (const auto& k : m.cameras)
      if (k.width == uint64_t(c.width) && k.height == uint64_t(c.height) && k.params == params) cam_id = k.id;
    if (!cam_id) {
      cam_id = uint32_t(m.cameras.size() + 1);
      m.cameras.push_back({cam_id, ColmapModelId::Pinhole, uint64_t(c.width), uint64_t(c.height), params});
    }
    ColmapImage im;
    im.id = uint32_t(i + 1);
    im.camera_id = cam_id;
    im.name = s.views[i].name + ext;
    colmap_world_to_cam(c.c2w, im.qvec, im.tvec);
    m.images.push_back(im);
  }
  const size_t nv = s.mesh.positions.size();
  const size_t stride = max_points ? std::max<size_t>(1, (nv + max_points - 1) / max_points) : nv + 1;
  for (size_t v = 0; v < nv; v += stride) m.points.push_back(s.mesh.positions[v]);
  return m;
}

std::string mesh_to_obj(const Mesh& mesh) {
  std::ostringstream o;
  o.precision(9);
  for (const Vec3f& p : mesh.positions) o << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (size_t obj = 0; obj < mesh.num_objects(); ++obj) {
    o << "o " << mesh.object_names[obj] << '\n';
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      if (size_t(mesh.object_id[t]) == obj) {
        const auto& tri = mesh.triangles[t];
        o << "f " << tri[0] + 1 << ' ' << tri[1] + 1 << ' ' << tri[2] + 1 << '\n';
      }
  }
  return o.str();
}

void write_colmap_folder(const Scene& s, const fs::path& out, const ColmapExportOptions& opt) {
  const bool jpeg = s.ldr && opt.exif_jpeg;
  const std::string ext = !s.ldr ? ".exr" : jpeg ? ".jpg" : ".png";
  fs::create_directories(out / "images");
  write_colmap_model(out / "sparse" / "0", colmap_model_of(s, ext), opt.binary);
  for (const View& v : s.views)
    write_image(out / "images" / (v.name + ext), v.image,
                jpeg ? std::vector<ImageAttribute>{{"ExposureTime", v.exposure}} : std::vector<ImageAttribute>{});
  {
    std::ofstream f(out / "scene.obj");
    f << mesh_to_obj(s.mesh);
    if (!f) throw std::runtime_error((out / "scene.obj").string() + ": cannot write");
  }
  const fs::path gt = out / "ground_truth";
  for (const View& v : s.views) {
    if (opt.truth && !v.truth.albedo.empty()) {
      const std::pair<const char*, const Image*> maps[] = {{"BaseCol", &v.truth.albedo},
                                                           {"Roughness", &v.truth.roughness},
                                                           {"Metallic", &v.truth.metallic},
                                                           {"Emit", &v.truth.emission}};
      for (const auto& [folder, im] : maps) {
        if (im->empty()) continue;
        fs::create_directories(gt / folder);
        write_image(gt / folder / (v.name + ".exr"), *im);
      }
    }
    if (opt.object_index && !v.object_index.empty()) {
      Image ids(v.camera.width, v.camera.height, 1);
      for (size_t p = 0; p < v.object_index.size(); ++p) ids.data[p] = float(v.object_index[p]);
      fs::create_directories(gt / "IndexMA");
      write_image(gt / "IndexMA" / (v.name + ".exr"), ids);
    }
  }
}

}  // namespace iif::scene

#include "scene/exif_exposure.h"

#include <OpenImageIO/imageio.h>

#include <cmath>

#include "scene/brackets.h"

namespace iif::scene {
namespace {

double positive_attribute(const OIIO::ImageSpec& spec, const char* name) {
  const OIIO::ParamValue* p = spec.find_attribute(name);
  if (!p) return 0;
  const double v = p->get_float();
  return std::isfinite(v) && v > 0 ? v : 0;
}

}  // namespace

ExifExposure read_exif_exposure(const std::filesystem::path& path) {
  ExifExposure e;
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) {
    (void)OIIO::geterror();  // clear it: the image reader reports the file itself
    return e;
  }
  const OIIO::ImageSpec& spec = in->spec();
  e.seconds = positive_attribute(spec, "ExposureTime");
  e.f_number = positive_attribute(spec, "FNumber");
  e.iso = positive_attribute(spec, "Exif:PhotographicSensitivity");
  if (e.iso == 0) e.iso = positive_attribute(spec, "Exif:ISOSpeedRatings");
  return e;
}

std::optional<std::vector<float>> relative_exposures(const std::vector<ExifExposure>& exif,
                                                     const std::vector<std::filesystem::path>& files,
                                                     std::string* why, std::string* note) {
  if (exif.empty()) return std::vector<float>{};
  bool all_iso = true, all_f = true;
  for (size_t i = 0; i < exif.size(); ++i) {
    if (exif[i].seconds <= 0) {
      if (why) *why = (i < files.size() ? files[i].string() : "entry " + std::to_string(i)) + " has no EXIF ExposureTime";
      return std::nullopt;
    }
    all_iso = all_iso && exif[i].iso > 0;
    all_f = all_f && exif[i].f_number > 0;
  }
  if (note) {
    const char* missing = !all_iso && !all_f ? "ISO and FNumber are" : !all_iso ? "ISO is" : !all_f ? "FNumber is" : "";
    *note = *missing ? std::string(missing) + " missing in some files and taken as constant" : "";
  }
  std::vector<double> h(exif.size());
  for (size_t i = 0; i < exif.size(); ++i)
    h[i] = exif[i].seconds * (all_iso ? exif[i].iso : 1.0) / (all_f ? exif[i].f_number * exif[i].f_number : 1.0);
  const double median = upper_median(h);  // the median the brackets are judged against
  std::vector<float> out(h.size());
  for (size_t i = 0; i < h.size(); ++i) out[i] = float(h[i] / median);
  return out;
}

}  // namespace iif::scene

// Relative exposures of LDR photos from their EXIF: what a real capture records about auto-
// exposure and exposure brackets (scene/brackets.h), where a COLMAP folder or a transforms.json
// without per-frame 'exposure' says nothing.
//
// The sensor sees radiance × exposure, and a camera's exposure is proportional to
//   H = ExposureTime × ISO / FNumber²
// (shutter time, sensitivity, aperture area). Only ratios between views matter (the absolute
// scale trades against the emitters' and the albedo's), so the exposures are divided by their
// median: a capture at one setting gets 1 everywhere, as without EXIF.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace iif::scene {

// What one file's metadata says; 0 where a field is absent.
struct ExifExposure {
  double seconds = 0;   // ExposureTime
  double f_number = 0;  // FNumber
  double iso = 0;       // Exif:PhotographicSensitivity (ISOSpeedRatings)
};

// The fields of `path` (OpenImageIO's metadata: JPEG and TIFF carry EXIF; PNG files written by
// most tools do not). Never throws: an unreadable file reads as all 0.
ExifExposure read_exif_exposure(const std::filesystem::path& path);

// Exposures relative to their median, one per entry. ExposureTime must be in every entry, else
// nullopt with `why` naming the first file without it; ISO and FNumber enter where every entry
// has them and are taken as constant otherwise (`note` says which was left out).
std::optional<std::vector<float>> relative_exposures(const std::vector<ExifExposure>& exif,
                                                     const std::vector<std::filesystem::path>& files,
                                                     std::string* why, std::string* note);

}  // namespace iif::scene

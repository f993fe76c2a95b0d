// Reading the K single-view candidates per view from the published layout (docs/method.md §2):
//   <scene>/1_single_view_prediction/<version>/{albedo,roughness,metallic}/{view}_{k:03d}.png
// or the same under <scene>/train/ (where the published IIF pipeline writes them).
// where {view} is the view's name ("000_0001"). The first K files in sorted order are used.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "fusion/candidates.h"
#include "iif/hash.h"

namespace iif {

struct CandidateViewSpec {
  std::string name;  // file prefix, e.g. "000_0001"
  int width = 0, height = 0;
  bool skip = false;  // read nothing: the view gets no candidates (an empty entry, Candidates::has_view)
};

// <scene>/[train/]1_single_view_prediction/<version>; version "auto" takes the only subfolder.
// Throws std::runtime_error naming the folder when it is missing, when both layouts exist, and
// (for "auto") when there are several versions, listing them.
std::filesystem::path candidate_folder(const std::filesystem::path& scene_dir, const std::string& version);

// The first K files "<prefix>_*.png" in sorted order in folder; throws naming the folder when fewer.
std::vector<std::filesystem::path> candidate_files(const std::filesystem::path& folder, const std::string& prefix,
                                                   int K);

// Loads K candidates per view (none for a skipped view, whose files need not exist), resized
// (bilinear) to each view's resolution when they differ. Albedo uses channels 0..2 (a grey file is replicated), roughness and metallic channel 0.
std::shared_ptr<Candidates> import_candidates(const std::filesystem::path& scene_dir, const std::string& version,
                                              const std::vector<CandidateViewSpec>& views, int K);

// Hash of the names, sizes and modification times of every candidate file (cache fingerprint).
Hash128 candidate_fingerprint(const std::filesystem::path& scene_dir, const std::string& version);

}  // namespace iif

// `iif scene priors`: a new simulated prior version for an existing scene (cmd_scene_priors.cpp).
#pragma once
#include <string>
#include <vector>

#include "command.h"

namespace iif::cli {
extern const char* const kScenePriorsUsage;
int scene_priors_main(const std::vector<std::string>& args);  // args after `priors`
}  // namespace iif::cli

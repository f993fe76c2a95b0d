// verify_hash (verify.h): a value's content hash without its timing fields.
#include "iif/verify.h"

#include "iif/values.h"

namespace iif {
namespace {

nlohmann::json without_timings(const nlohmann::json& j) {
  if (j.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : j.items())
      if (!is_timing_name(k)) out[k] = without_timings(v);
    return out;
  }
  if (j.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : j) out.push_back(without_timings(v));
    return out;
  }
  return j;
}

}  // namespace

bool is_timing_name(std::string_view name) {
  constexpr std::string_view s = "seconds";
  if (name == s) return true;
  if (name.size() > s.size() + 1 && name.substr(0, s.size() + 1) == "seconds_") return true;
  return name.size() > s.size() + 1 && name.substr(name.size() - s.size() - 1) == "_seconds";
}

Hash128 verify_hash(const Value& value) {
  if (const auto* j = dynamic_cast<const Json*>(&value)) {
    const std::string text = without_timings(j->value).dump();  // dump() sorts keys: canonical
    return Hasher().str(value.type_name()).str(text).finish();
  }
  return value.content_hash();
}

}  // namespace iif

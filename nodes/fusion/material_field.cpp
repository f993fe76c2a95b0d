#include "fusion/material_field.h"

#include <map>
#include <mutex>

#include "iif/registry.h"

namespace iif {
namespace {

struct KindTable {
  std::mutex mutex;
  std::map<std::string, MaterialField::Loader> loaders;
};
KindTable& kinds() {
  static KindTable t;  // function-local: safe to use from other static initialisers
  return t;
}

}  // namespace

void MaterialField::register_kind(const std::string& kind, Loader loader) {
  auto& t = kinds();
  std::lock_guard lock(t.mutex);
  t.loaders[kind] = loader;
}

std::shared_ptr<const MaterialField> MaterialField::deserialize(Reader& r) {
  const std::string kind = r.str();
  Loader loader = nullptr;
  {
    auto& t = kinds();
    std::lock_guard lock(t.mutex);
    auto it = t.loaders.find(kind);
    if (it != t.loaders.end()) loader = it->second;
  }
  if (!loader) throw FormatError("MaterialField: unknown kind '" + kind + "' (no loader registered)");
  return loader(r);
}

IIF_REGISTER_TYPE(MaterialField);

}  // namespace iif

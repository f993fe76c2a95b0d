// Values: the immutable, shared, typed data that flows along graph edges.
//
// A value type is a class deriving from iif::Value that declares
//   static constexpr const char* kTypeName;      // registered port type name, e.g. "Scene"
//   static constexpr uint32_t kTypeVersion;      // bump when the serialised layout changes
//   static constexpr const char* kTypeDoc;       // one line for `iif nodes`
//   void serialize(Writer&) const override;
//   static std::shared_ptr<const T> deserialize(Reader&);
// and is registered once with IIF_REGISTER_TYPE(T) (see registry.h).
#pragma once
#include <memory>
#include <mutex>
#include <string>

#include "iif/hash.h"
#include "iif/serialize.h"

namespace iif {

class Value {
 public:
  virtual ~Value() = default;
  virtual std::string type_name() const = 0;
  virtual void serialize(Writer& w) const = 0;

  // Content hash, computed once on first use. Two values of one type with the same
  // content have the same hash; the type name is part of it.
  Hash128 content_hash() const {
    std::call_once(hash_once_, [this] { hash_ = Hasher().str(type_name()).hash(compute_hash()).finish(); });
    return hash_;
  }

 protected:
  // Default: hash of the serialised bytes. Large types may override with something cheaper.
  virtual Hash128 compute_hash() const {
    Writer w;
    serialize(w);
    return hash_bytes(w.buffer().data(), w.buffer().size());
  }

 private:
  mutable std::once_flag hash_once_;
  mutable Hash128 hash_;
};

using ValuePtr = std::shared_ptr<const Value>;

// CRTP helper that supplies type_name() from T::kTypeName.
template <class T>
class TypedValue : public Value {
 public:
  std::string type_name() const override { return T::kTypeName; }
};

}  // namespace iif

// The generic value types the engine ships: numbers, text, JSON, dense float tensors and
// file sets. Domain types (Scene, MaterialField, ...) register themselves the same way.
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "iif/value.h"

namespace iif {

class Number final : public TypedValue<Number> {
 public:
  static constexpr const char* kTypeName = "Number";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "one double-precision number";
  explicit Number(double v) : value(v) {}
  void serialize(Writer& w) const override { w.pod(value); }
  static std::shared_ptr<const Number> deserialize(Reader& r) { return std::make_shared<Number>(r.pod<double>()); }
  const double value;
};

class Text final : public TypedValue<Text> {
 public:
  static constexpr const char* kTypeName = "Text";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "a UTF-8 string";
  explicit Text(std::string v) : value(std::move(v)) {}
  void serialize(Writer& w) const override { w.str(value); }
  static std::shared_ptr<const Text> deserialize(Reader& r) { return std::make_shared<Text>(r.str()); }
  const std::string value;
};

class Json final : public TypedValue<Json> {
 public:
  static constexpr const char* kTypeName = "Json";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "a JSON document";
  explicit Json(nlohmann::json v) : value(std::move(v)) {}
  void serialize(Writer& w) const override { w.str(value.dump()); }  // dump() sorts keys: canonical
  static std::shared_ptr<const Json> deserialize(Reader& r);
  const nlohmann::json value;
};

// Dense row-major float tensor; images are [H, W, C].
class Tensor final : public TypedValue<Tensor> {
 public:
  static constexpr const char* kTypeName = "Tensor";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "dense row-major float32 tensor (images are [H, W, C])";
  Tensor(std::vector<int64_t> shape, std::vector<float> data);
  void serialize(Writer& w) const override {
    w.vec(shape);
    w.vec(data);
  }
  static std::shared_ptr<const Tensor> deserialize(Reader& r);
  size_t size() const { return data.size(); }
  const std::vector<int64_t> shape;
  const std::vector<float> data;
};

// Files a node wants written under the run's output folder (`--out`). Nodes never write
// into the output folder themselves: that way a cached node still produces its files.
class FileSet final : public TypedValue<FileSet> {
 public:
  static constexpr const char* kTypeName = "FileSet";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "named files (relative path -> bytes) written to the output folder";
  struct File {
    std::string path;  // relative, '/'-separated, no '..'
    std::vector<unsigned char> bytes;
  };
  explicit FileSet(std::vector<File> files);
  void serialize(Writer& w) const override;
  static std::shared_ptr<const FileSet> deserialize(Reader& r);
  const std::vector<File> files;
};

}  // namespace iif

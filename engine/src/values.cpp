#include "iif/values.h"

#include "iif/registry.h"

namespace iif {

std::shared_ptr<const Json> Json::deserialize(Reader& r) {
  auto text = r.str();
  auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw FormatError("serialised Json value is not valid JSON");
  return std::make_shared<Json>(std::move(j));
}

Tensor::Tensor(std::vector<int64_t> s, std::vector<float> d) : shape(std::move(s)), data(std::move(d)) {
  int64_t n = 1;
  for (auto e : shape) {
    if (e < 0) throw std::invalid_argument("Tensor: negative extent");
    n *= e;
  }
  if (static_cast<size_t>(n) != data.size())
    throw std::invalid_argument("Tensor: shape holds " + std::to_string(n) + " elements, data " +
                                std::to_string(data.size()));
}

std::shared_ptr<const Tensor> Tensor::deserialize(Reader& r) {
  auto shape = r.vec<int64_t>();
  auto data = r.vec<float>();
  try {
    return std::make_shared<Tensor>(std::move(shape), std::move(data));
  } catch (const std::invalid_argument& e) {
    throw FormatError(e.what());
  }
}

FileSet::FileSet(std::vector<File> f) : files(std::move(f)) {
  for (const auto& file : files) {
    if (file.path.empty() || file.path.front() == '/' || file.path.find("..") != std::string::npos)
      throw std::invalid_argument("FileSet: path must be relative without '..': '" + file.path + "'");
  }
}

void FileSet::serialize(Writer& w) const {
  w.pod<uint64_t>(files.size());
  for (const auto& f : files) {
    w.str(f.path);
    w.vec(f.bytes);
  }
}

std::shared_ptr<const FileSet> FileSet::deserialize(Reader& r) {
  auto n = r.pod<uint64_t>();
  std::vector<File> files;
  for (uint64_t i = 0; i < n; ++i) {
    File f;
    f.path = r.str();
    f.bytes = r.vec<unsigned char>();
    files.push_back(std::move(f));
  }
  try {
    return std::make_shared<FileSet>(std::move(files));
  } catch (const std::invalid_argument& e) {
    throw FormatError(e.what());
  }
}

IIF_REGISTER_TYPE(Number);
IIF_REGISTER_TYPE(Text);
IIF_REGISTER_TYPE(Json);
IIF_REGISTER_TYPE(Tensor);
IIF_REGISTER_TYPE(FileSet);

}  // namespace iif

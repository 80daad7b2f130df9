// A converted SwinDePose checkpoint (.vkpw): its configuration, its objects and its tensors,
// validated against the tensor list the configuration implies before anything is uploaded.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/model_config.h"
#include "models/format/tensor_file.h"

namespace vkpose {

class ModelWeights {
 public:
  // Opens, parses and validates; every error names the file and the tensor or key.
  static ModelWeights load(const std::string& path);

  const ModelConfig& config() const { return config_; }
  const std::vector<ObjectInfo>& objects() const { return objects_; }
  const std::vector<std::string>& class_names() const { return class_names_; }
  const std::string& path() const { return file_->path(); }
  const std::string& source_sha256() const { return sha256_; }
  // The tensor, checked against its expected shape at load time.
  const FileTensor& tensor(const std::string& name) const { return file_->get(name); }
  // The mapped file: its tensors' data stay valid while a copy of this pointer lives.
  const std::shared_ptr<const TensorFile>& file() const { return file_; }
  std::vector<float> f32(const std::string& name) const { return tensor(name).to_f32(); }
  // Whether the file carries the object's sampled surface (surface.<class_index>.points and
  // .normals, F32 [M, 3], object frame, metres; convert.py --mesh), checked at load.
  bool has_surface(int class_index) const;
  size_t tensor_count() const { return file_->tensors().size(); }
  uint64_t parameter_count() const;
  // Throws unless the file records a data checksum and the data matches it.
  void verify_data_checksum() const { file_->verify_data_checksum(); }
  const std::string& data_sha256() const { return file_->metadata("vkpose.data_sha256"); }
  std::string summary() const;
  // After the weights are uploaded: their file pages leave the process's memory (TensorFile).
  void release_tensor_pages() const { file_->release_pages(); }

 private:
  std::shared_ptr<const TensorFile> file_;
  ModelConfig config_;
  std::vector<ObjectInfo> objects_;
  std::vector<std::string> class_names_;
  std::string sha256_;
};

// Every tensor a converted file of this configuration holds, with its shape (the layouts of
// weights_converter/README.md: linear/1x1 weights [in, out], kxk conv weights [kh, kw, in, out],
// BatchNorm folded into conv weight + bias).
std::map<std::string, Shape> expected_tensors(const ModelConfig& c);
// The surface tensors' names of a class.
std::string surface_points_tensor(int class_index);
std::string surface_normals_tensor(int class_index);

ModelConfig parse_model_config(const std::string& json, const std::string& source);

}  // namespace vkpose

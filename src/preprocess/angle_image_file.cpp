#include "src/preprocess/angle_image_file.h"

#include "engine/error.h"
#include "models/format/tensor_file.h"

namespace vkpose {

std::vector<float> read_angle_image(const std::string& path, const ModelConfig& c) {
  const auto f = TensorFile::open(path);
  const char* name = "pre.nrm_angles";
  if (!f->has(name)) throw Error(f->path() + ": no tensor '" + name + "' (the angle image file needs the angle codes)");
  const FileTensor& t = f->get(name);
  t.expect(FileDType::U8, {1, 3, c.img_h, c.img_w});
  const int64_t pixels = int64_t(c.img_h) * c.img_w;
  std::vector<float> image(size_t(pixels * 3));
  for (int64_t ch = 0; ch < 3; ++ch)
    for (int64_t p = 0; p < pixels; ++p) image[size_t(p * 3 + ch)] = float(t.data[ch * pixels + p]);
  return image;
}

}  // namespace vkpose

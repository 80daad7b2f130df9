// The BOP annotation readers on one JSON input: scene_gt.json, and the same bytes as
// scene_camera.json, scene_gt_info.json, models_info.json and test_targets_bop19.json.
#include "src/io/bop_dataset.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vkpose::fuzz::write_input(data, size, ".json");
  vkpose::fuzz::expect_clean([&] { vkpose::read_scene_gt(path); });
  vkpose::fuzz::expect_clean([&] { vkpose::read_scene_camera(path); });
  vkpose::fuzz::expect_clean([&] { vkpose::read_scene_gt_visib_fract(path); });
  vkpose::fuzz::expect_clean([&] { vkpose::read_models_info(path); });
  vkpose::fuzz::expect_clean([&] { vkpose::read_targets(path); });
  return 0;
}

// Image branch parity (Swin-T stages, UPerHead, features sampled at the chosen pixels) against
// the PyTorch reference's golden tensors, on the committed tiny set and the full LineMod set.
#include "engine/graph.h"
#include "models/image_branch.h"
#include "tests/golden.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

constexpr double kTolerance = 1e-3;  // max-abs error <= 1e-3 x RMS of the reference tensor

void check_image_branch(Context& ctx, const std::string& dir, const std::string& golden_file = "golden.safetensors") {
  ModelWeights weights = ModelWeights::load(dir + "/model.vkpw");
  auto golden = TensorFile::open(dir + "/" + golden_file);
  const ModelConfig& c = weights.config();
  const FileTensor& angles = golden->get("pre.nrm_angles");  // [1, 3, H, W] u8
  const FileTensor& choose = golden->get("pre.choose");
  const int64_t H = angles.shape[2], W = angles.shape[3], N = choose.numel();

  Graph g(ctx, "image branch");
  WeightTensors w(g, weights);
  Tensor image = g.input("angles", {DType::F32, {H, W, 3}});
  Tensor pixels = g.input("choose", {DType::I32, {N}});
  ImageBranch b = add_image_branch(w, image, pixels);
  g.output("patch_embed", b.swin.patch_embed);
  for (int s = 0; s < c.stages(); ++s) g.output("swin" + std::to_string(s), b.swin.stages[s]);
  g.output("psp", b.uper.psp);
  g.output("uper", b.uper.out);
  g.output("features", b.point_features);
  auto prog = g.compile();
  prog->write_input("angles", channels_last(angles));
  prog->write_input("choose", choose.to_i32());
  prog->run();
  if (golden->has("net.swin.patch_embed"))
    expect_parity(prog->output_f32("patch_embed"), channels_last(golden->get("net.swin.patch_embed")), kTolerance,
                  "swin.patch_embed");
  for (int s = 0; s < c.stages(); ++s)
    expect_parity(prog->output_f32("swin" + std::to_string(s)),
                  channels_last(golden->get("net.swin.out" + std::to_string(s))), kTolerance,
                  "swin.out" + std::to_string(s));
  expect_parity(prog->output_f32("psp"), channels_last(golden->get("net.uper.psp_out")), kTolerance, "uper.psp_out");
  expect_parity(prog->output_f32("uper"), channels_last(golden->get("net.uper.out")), kTolerance, "uper.out");
  expect_parity(prog->output_f32("features"), channels_last(golden->get("net.img.nrm_emb_c")), kTolerance,
                "img.nrm_emb_c");
}

TEST_F(VkTest, ImageBranchMatchesReferenceTiny) { check_image_branch(ctx(), tiny_dir()); }
TEST_F(VkTest, ImageBranchMatchesReferenceLineMod) { check_image_branch(ctx(), lm_dir()); }
// Sizes where every stage pads differently (97x131: 25x33, 13x17, 7x9, 4x5 grids).
TEST_F(VkTest, ImageBranchMatchesReferenceLineMod97x131) {
  check_image_branch(ctx(), lm_dir(), "image_97x131.safetensors");
}
TEST_F(VkTest, ImageBranchMatchesReferenceLineMod200x200) {
  check_image_branch(ctx(), lm_dir(), "image_200x200.safetensors");
}

}  // namespace
}  // namespace vkpose::test

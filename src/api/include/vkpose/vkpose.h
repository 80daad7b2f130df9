// vkpose: 6D object poses from one depth image on any Vulkan device. The one header a user needs.
//
//   #include <vkpose/vkpose.h>
//   vkpose::Estimator est("model.vkpw");                       // loads, compiles, uploads once
//   std::vector<vkpose::Pose> poses =
//       est.estimate(vkpose::DepthU16{pixels, width, height, 1.0}, {fx, fy, cx, cy});
//
// Errors (<vkpose/error.h>): every function throws vkpose::Error (a std::runtime_error) with a
// one-line message naming the file, parameter or size at fault: vkpose::InputError where a file
// or argument is bad (the same input fails again), vkpose::DeviceError where the Vulkan device
// failed (OutOfDeviceMemory, DeviceLost; vk_result() is the VkResult).
//
// Threads: an Estimator is NOT safe to share between threads (estimate() reuses one recorded
// command buffer and its input/output buffers); use it from one thread at a time. Estimators
// used in different threads at once are safe: each owns its own Vulkan instance, device and
// queue (tests/test_api.cpp runs two in two threads).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <vkpose/error.h>
#include <vkpose/version.h>

namespace vkpose {

// Pinhole intrinsics in pixels (OpenCV convention: x right, y down, z forward).
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// A depth image the caller owns, row-major, `row_stride_bytes` between rows (0: packed).
// uint16 depth with `scale_mm` millimetres per unit (ROS 16UC1: 1.0); 0 = no measurement.
struct DepthU16 {
  const uint16_t* data = nullptr;
  int width = 0, height = 0;
  double scale_mm = 1.0;
  size_t row_stride_bytes = 0;
};
// float32 depth in metres (ROS 32FC1); 0, NaN, infinities and negative values = no measurement.
struct DepthMetres {
  const float* data = nullptr;
  int width = 0, height = 0;
  size_t row_stride_bytes = 0;
};
// 8-bit RGB, packed rows: only for models trained on colour (image_modality rgb); the colour
// image of the depth's camera, of the depth's size (registered to it pixel by pixel).
struct ColorRgb8 {
  const uint8_t* data = nullptr;
  int width = 0, height = 0;
};

// What the network sees of a frame (Estimator::model_input): the depth mapped to the model's
// input size, in the input's unit, and the intrinsics adjusted to it.
struct ModelInput {
  std::vector<uint16_t> depth;
  int width = 0, height = 0;
  Intrinsics camera;
  std::vector<uint8_t> rgb;  // the colour image, when given, mapped the same way (packed R, G, B)
};

// A pose of an intermediate step (Pose::network, refined, initial). p_camera = R p_object + t.
struct StagePose {
  std::array<std::array<double, 3>, 3> R{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::array<double, 3> t{};
  bool found = false;  // the step produced a pose
};

// One object of the model in one frame. p_camera = R p_object + t.
struct Pose {
  int id = 0;            // the dataset's object id (LineMod ape: 1)
  std::string name;
  bool found = false;    // false: R is the identity, t zero, and `reason` says why
  std::string reason;
  std::array<std::array<double, 3>, 3> R{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};  // R[row][col]
  std::array<double, 3> t{};  // metres, in the frame of the camera the depth came from
  // verified: the share of the object's visible pixels at this pose whose measured depth agrees
  // with the rendered surface (0..1; found needs EstimatorSettings' thresholds); unverified (no
  // surface in the model, or refinement off): the share of the object's points whose centre vote agreed.
  double score = 0;
  bool verified = false;
  int points = 0;             // points labelled with the object (on the pose's window)
  std::array<int, 4> window{};  // x, y, width, height of the frame region the network saw for this pose
  std::string refinement;     // "icp", or "none: <why>"
  StagePose network;          // the network's pose on the first window, before hypotheses, ICP and verification
  StagePose refined;          // that pose after ICP alone
  StagePose initial;          // the chosen hypothesis before its ICP
  double residual_m = 0;      // RMS point-to-plane residual of the final ICP
  double inlier_fraction = 0; // share of the object's measured points within the ICP's inlier distance
  double visible_fraction = 0;  // share of the rendered object whose depth was measured and not occluded
  double in_image_fraction = 0; // share of the object's camera-facing surface inside the image
  double outline_fraction = 0;  // share of its outline where the measured depth jumps back (an object's edge)
  int hypotheses = 0;         // poses refined and compared
};

// How the network stores activations and conv/linear weights; arithmetic is fp32 either way.
enum class Precision {
  Auto,  // fp16 on GPUs with 16-bit storage, fp32 on CPU devices (lavapipe: faster there); then
         // whichever fits the device's memory budget
  FP32,
  FP16,  // fp16 storage (storageBuffer16BitAccess): half the memory and bandwidth; a device
         // without 16-bit storage refuses it
};
// "auto", "fp32" or "fp16"; throws naming `what` otherwise.
Precision parse_precision(const std::string& text, const std::string& what = "precision");

// How a depth image of another size than the model's input is mapped onto it.
enum class CameraFit {
  Auto,    // from the model's input geometry: a window model on a larger frame searches it (the
           // frame at the trained focal length, object proposals choose the windows); a
           // whole-frame model (or a file that does not record its geometry): Resize
  Resize,  // nearest-neighbour resize that covers the input (aspect kept), centre crop; at most 2x up
  Crop,    // one window of the input's size, no resize, at crop_x, crop_y (or centred)
};

struct EstimatorSettings {
  // "" = $VKPOSE_DEVICE, else the default order discrete > integrated > virtual > CPU; otherwise
  // a device index or a substring of its name (`vkpose info --all` lists them).
  std::string device;
  Precision precision = Precision::Auto;
  uint32_t seed = 0;       // the point selection's random seed
  bool profile = false;    // per-dispatch GPU timestamps, for timings_report()
  bool validation = false; // the Khronos validation layer (also on with $VKPOSE_VALIDATION=1)
  // Device memory the estimator may use, in MiB (0: the device's budget, or
  // $VKPOSE_DEVICE_MEMORY_MIB): a tight budget drops Winograd's larger weights first, and a model
  // that does not fit even then is refused naming the need and the budget.
  uint64_t device_memory_mib = 0;
  CameraFit fit = CameraFit::Auto;
  int crop_x = -1, crop_y = -1;  // CameraFit::Crop: the window's top-left pixel; -1: centred
  // Where the model carries the objects' surfaces (convert.py --mesh): refine every network pose
  // by ICP, try it turned about the object's up axis, and verify the result against the depth.
  bool refine = true;
  int max_windows = 4;      // network runs per frame when proposals choose the windows
  int yaw_hypotheses = 12;  // poses per window and object refined and compared (1: the network's alone)
  // Per-shape kernel choices measured by `vkpose tune` (vkpose/tune.h): the file's entry for this
  // device, driver, build, device profile and precision replaces the kernel rules for its shapes.
  // "" = the default file: $VKPOSE_TUNING_FILE, else $XDG_CACHE_HOME/vkpose/tuning.json or
  // ~/.cache/vkpose/tuning.json. No file: the rules; a file without this entry, or unreadable:
  // the rules and one warning line on stderr.
  std::string tuning_file;
  bool use_tuning = true;  // false: the rules, whatever the file holds
};

// What the model expects and recognises.
struct ModelSummary {
  std::string path, config;
  int input_width = 0, input_height = 0;  // the network's depth image
  int points = 0;                         // points sampled per frame
  double depth_unit_mm = 1.0;             // millimetres per unit of the model's depth
  bool color_input = false;               // trained on colour: estimate() needs a ColorRgb8
  std::vector<std::pair<int, std::string>> objects;  // (id, name)
};

// Milliseconds of the last estimate() (wall clock).
struct FrameStats {
  int valid_pixels = 0;      // non-zero depth pixels after the hole filling
  double cpu_before_ms = 0;  // conversion, object proposals, hole filling, point selection, back-projection
  double gpu_ms = 0;         // input upload, the recorded network, read-back (every window)
  double cpu_after_ms = 0;   // voting, the keypoint fit, refinement and verification
  int windows = 0;           // network runs
  double total_ms = 0;
};

// The memory blocks an estimator's allocator holds now: what must not grow frame after frame.
struct MemoryInUse {
  uint64_t device_bytes = 0;   // device-local (weights, activations, inputs and outputs)
  uint64_t staging_bytes = 0;  // host-visible (uploads and read-backs)
};

// One frame of Estimator::estimate_stream, owned by the stream.
struct StreamFrame {
  std::vector<uint16_t> depth;  // row-major, packed
  int width = 0, height = 0;
  double scale_mm = 1.0;        // millimetres per unit
  Intrinsics camera;
  std::vector<uint8_t> rgb;     // colour models only: packed R, G, B of the depth's size
};

class Estimator;
namespace io {  // vkpose/io.h
struct DepthFile;
void write_overlay(const std::string& path, const Estimator& estimator, const DepthFile& depth, const Intrinsics& camera,
                   const std::vector<Pose>& poses, const std::string& mesh_ply, const std::string& scene_gt);
}  // namespace io

class Estimator {
 public:
  // Loads and validates the model, creates a Vulkan context on the chosen device, compiles the
  // network for the model's input size and uploads the weights.
  explicit Estimator(const std::string& model_path, const EstimatorSettings& settings = {});
  ~Estimator();
  Estimator(Estimator&&) noexcept;
  Estimator& operator=(Estimator&&) noexcept;

  // One pose per object of a LineMod model (found or not); YCB models: one per detected object.
  // `color` only for colour models. Reuses the recorded command buffer frame after frame.
  // Any camera: a depth image of another size than the model's input is mapped onto it as
  // settings.fit says, the intrinsics adjusted (src/preprocess/camera_mapping.h states the
  // mapping exactly); the poses are in the frame of the given camera. What cannot be mapped (an
  // upscale beyond 2, a crop window outside the image) is refused with the sizes named.
  // Colour models: `color` has the depth's size and is mapped with it (the same source pixels).
  std::vector<Pose> estimate(const DepthU16& depth, const Intrinsics& camera, const ColorRgb8* color = nullptr);
  std::vector<Pose> estimate(const DepthMetres& depth, const Intrinsics& camera, const ColorRgb8* color = nullptr);

  // Frames 0..count-1 as a pipeline: while the GPU runs frame k (on the calling thread), a
  // second thread runs load(k+1) and the CPU preprocessing of frame k+1 (hole filling, point
  // selection, back-projection) and a third the voting and fit of frame k-1 and done(k-1).
  // `done` is called in frame order, one call at a time; the poses equal estimate()'s.
  // overlap = false runs the same steps one frame after another (for comparison). An exception
  // in load, done or a frame stops the stream and is rethrown here.
  using FrameLoader = std::function<StreamFrame(size_t index)>;
  using FrameDone = std::function<void(size_t index, const std::vector<Pose>& poses, const FrameStats& stats)>;
  void estimate_stream(size_t count, const FrameLoader& load, const FrameDone& done, bool overlap = true);

  // The depth, intrinsics (and colour) estimate() would feed the network for this frame (its
  // first window when proposals choose several).
  ModelInput model_input(const DepthU16& depth, const Intrinsics& camera, const ColorRgb8* color = nullptr) const;

  const ModelSummary& model() const;
  std::string device_name() const;
  // The device's driver and its version (lavapipe: and its vector width), e.g. "llvmpipe, Mesa
  // 22.3.6, 512-bit vectors (LP_NATIVE_VECTOR_WIDTH=512 set by vkpose (AVX-512 host))".
  std::string driver_description() const;
  const FrameStats& last_frame() const;
  // Whether a tuning is in use: "FILE, N of M shapes" (M: the network's tunable shapes, N: those
  // the tuning chose for) or "none (rules)" / "none (rules; FILE: stale)" / "... corrupt)".
  std::string tuning_report() const;
  // Per-stage and (with settings.profile) per-op GPU times of the last frame, and memory_report().
  std::string timings_report() const;
  // Device memory (weights, activations, inputs/outputs, peak, budget), the staging high-water
  // mark and the process's peak resident memory so far.
  std::string memory_report() const;
  // Safe to call from estimate_stream's `done` callback (the allocator locks).
  MemoryInUse memory_in_use() const;

 private:
  struct Impl;  // src/api/estimator_impl.h
  friend void io::write_overlay(const std::string&, const Estimator&, const io::DepthFile&, const Intrinsics&,
                                const std::vector<Pose>&, const std::string&, const std::string&);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vkpose

// The Python module:  import vkpose; est = vkpose.Estimator("model.vkpw")
//                     poses = est.estimate(depth, (fx, fy, cx, cy))
// `depth`: a 2-D numpy uint16 array (with depth_scale_mm=, default the model's unit) or float32
// array in metres; `color=` a (height, width, 3) uint8 RGB array for colour models. Errors raise RuntimeError with vkpose's message; the GIL is released while an
// estimate runs, and one lock per Estimator lets Python threads share it (one frame at a time).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mutex>
#include <optional>
#include <stdexcept>
#include <tuple>

#include <vkpose/diagnostics.h>
#include <vkpose/error.h>
#include <vkpose/vkpose.h>

namespace py = pybind11;

namespace {

struct PyEstimator {
  vkpose::Estimator estimator;
  std::mutex lock;
};

py::array_t<double> matrix(const vkpose::Pose& p) {
  py::array_t<double> a({3, 3});
  auto m = a.mutable_unchecked<2>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = p.R[i][j];
  return a;
}

py::array_t<double> vector3(const vkpose::Pose& p) {
  py::array_t<double> a(3);
  auto v = a.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) v(i) = p.t[i];
  return a;
}

template <class T>
py::array_t<T, py::array::c_style> contiguous_2d(const py::array& depth) {
  auto a = py::array_t<T, py::array::c_style>::ensure(depth);
  if (!a) throw std::runtime_error("depth: cannot read the array as a contiguous 2-D array");
  if (a.ndim() != 2)
    throw std::runtime_error("depth: expected a 2-D array (height, width), got " + std::to_string(a.ndim()) +
                             " dimensions");
  return a;
}

using RgbArray = py::array_t<uint8_t, py::array::c_style>;

// A (height, width, 3) uint8 array, or none.
std::optional<RgbArray> contiguous_rgb(const std::optional<py::array>& color) {
  if (!color) return std::nullopt;
  if (!color->dtype().is(py::dtype::of<uint8_t>()))
    throw std::runtime_error("color: expected a uint8 array, got dtype " + std::string(py::str(color->dtype())));
  auto a = RgbArray::ensure(*color);
  if (!a || a.ndim() != 3 || a.shape(2) != 3)
    throw std::runtime_error("color: expected a (height, width, 3) RGB array");
  return a;
}

vkpose::ColorRgb8 rgb_view(const std::optional<RgbArray>& a) {
  return a ? vkpose::ColorRgb8{a->data(), int(a->shape(1)), int(a->shape(0))} : vkpose::ColorRgb8{};
}

std::vector<vkpose::Pose> estimate(PyEstimator& self, const py::array& depth, std::tuple<double, double, double, double> k,
                                   std::optional<double> depth_scale_mm, const std::optional<py::array>& color) {
  const vkpose::Intrinsics camera{std::get<0>(k), std::get<1>(k), std::get<2>(k), std::get<3>(k)};
  const std::optional<RgbArray> rgb_array = contiguous_rgb(color);
  const vkpose::ColorRgb8 rgb = rgb_view(rgb_array);
  const vkpose::ColorRgb8* rgb_ptr = rgb_array ? &rgb : nullptr;
  if (depth.dtype().is(py::dtype::of<uint16_t>())) {
    auto a = contiguous_2d<uint16_t>(depth);
    const vkpose::DepthU16 view{a.data(), int(a.shape(1)), int(a.shape(0)),
                                depth_scale_mm.value_or(self.estimator.model().depth_unit_mm), 0};
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> guard(self.lock);
    return self.estimator.estimate(view, camera, rgb_ptr);
  }
  if (depth.dtype().is(py::dtype::of<float>())) {
    if (depth_scale_mm) throw std::runtime_error("depth_scale_mm: a float32 depth is in metres; the scale is for uint16 depth");
    auto a = contiguous_2d<float>(depth);
    const vkpose::DepthMetres view{a.data(), int(a.shape(1)), int(a.shape(0)), 0};
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> guard(self.lock);
    return self.estimator.estimate(view, camera, rgb_ptr);
  }
  throw std::runtime_error("depth: expected a uint16 array (with depth_scale_mm) or a float32 array in metres, got dtype " +
                           std::string(py::str(depth.dtype())));
}

// The depth and intrinsics (and colour, when given) the network would see: any camera mapped to
// the model's input. (depth, intrinsics), or (depth, intrinsics, color) with `color`.
py::tuple model_input(PyEstimator& self, const py::array& depth, std::tuple<double, double, double, double> k,
                      const std::optional<py::array>& color) {
  if (!depth.dtype().is(py::dtype::of<uint16_t>())) throw std::runtime_error("depth: model_input takes a uint16 array");
  auto a = contiguous_2d<uint16_t>(depth);
  const std::optional<RgbArray> rgb_array = contiguous_rgb(color);
  const vkpose::ColorRgb8 rgb = rgb_view(rgb_array);
  const vkpose::ModelInput in = self.estimator.model_input(
      vkpose::DepthU16{a.data(), int(a.shape(1)), int(a.shape(0)), 1.0, 0},
      {std::get<0>(k), std::get<1>(k), std::get<2>(k), std::get<3>(k)}, rgb_array ? &rgb : nullptr);
  py::array_t<uint16_t> out({in.height, in.width});
  std::copy(in.depth.begin(), in.depth.end(), out.mutable_data());
  const py::tuple camera = py::make_tuple(in.camera.fx, in.camera.fy, in.camera.cx, in.camera.cy);
  if (!rgb_array) return py::make_tuple(out, camera);
  py::array_t<uint8_t> out_rgb({in.height, in.width, 3});
  std::copy(in.rgb.begin(), in.rgb.end(), out_rgb.mutable_data());
  return py::make_tuple(out, camera, out_rgb);
}

}  // namespace

PYBIND11_MODULE(vkpose, m) {
  m.doc() = "vkpose: 6D object poses from depth images on any Vulkan device";
  m.attr("__version__") = VKPOSE_VERSION_STRING;
  // vkpose's errors as exception classes (<vkpose/error.h>), all RuntimeErrors: a bad file or
  // argument (InputError) apart from a failing device (DeviceError and its kinds). Registered
  // base first: pybind11 tries the translators last-registered first.
  auto error = py::register_exception<vkpose::Error>(m, "Error", PyExc_RuntimeError);
  py::register_exception<vkpose::InputError>(m, "InputError", error.ptr());
  auto device_error = py::register_exception<vkpose::DeviceError>(m, "DeviceError", error.ptr());
  py::register_exception<vkpose::OutOfDeviceMemory>(m, "OutOfDeviceMemory", device_error.ptr());
  py::register_exception<vkpose::DeviceLost>(m, "DeviceLost", device_error.ptr());
  py::register_exception<vkpose::DeviceTimeout>(m, "DeviceTimeout", device_error.ptr());
  m.def("live_devices", &vkpose::live_device_count,
        "Vulkan devices this process holds now: one per Estimator not yet collected");

  py::class_<vkpose::Pose>(m, "Pose")
      .def_readonly("id", &vkpose::Pose::id)
      .def_readonly("name", &vkpose::Pose::name)
      .def_readonly("found", &vkpose::Pose::found)
      .def_readonly("reason", &vkpose::Pose::reason)
      .def_readonly("score", &vkpose::Pose::score)
      .def_readonly("points", &vkpose::Pose::points)
      .def_readonly("verified", &vkpose::Pose::verified)
      .def_readonly("window", &vkpose::Pose::window)
      .def_readonly("refinement", &vkpose::Pose::refinement)
      .def_property_readonly("R", &matrix, "3x3 rotation, object to camera")
      .def_property_readonly("t", &vector3, "translation in metres, camera frame")
      .def("__repr__", [](const vkpose::Pose& p) {
        return "<vkpose.Pose " + p.name + (p.found ? " found" : " not found") + " t=[" + std::to_string(p.t[0]) + ", " +
               std::to_string(p.t[1]) + ", " + std::to_string(p.t[2]) + "] score=" + std::to_string(p.score) + ">";
      });

  py::class_<PyEstimator>(m, "Estimator")
      .def(py::init([](const std::string& model, const std::string& device, const std::string& precision, uint32_t seed,
                       const std::string& fit, std::optional<std::pair<int, int>> crop, uint64_t device_memory_mib,
                       const std::string& refine, std::optional<std::string> tuning) {
             vkpose::EstimatorSettings s;
             s.device = device, s.precision = vkpose::parse_precision(precision), s.seed = seed;
             s.device_memory_mib = device_memory_mib;
             if (fit != "auto" && fit != "resize" && fit != "crop")
               throw std::runtime_error("fit '" + fit + "': expected auto, resize or crop");
             s.fit = fit == "crop" ? vkpose::CameraFit::Crop : fit == "resize" ? vkpose::CameraFit::Resize : vkpose::CameraFit::Auto;
             if (refine != "icp" && refine != "none") throw std::runtime_error("refine '" + refine + "': expected icp or none");
             s.refine = refine == "icp";
             if (tuning) s.tuning_file = *tuning, s.use_tuning = !tuning->empty();
             if (crop) {
               if (s.fit != vkpose::CameraFit::Crop) throw std::runtime_error("crop=(x, y) needs fit=\"crop\"");
               s.crop_x = crop->first, s.crop_y = crop->second;
             }
             py::gil_scoped_release release;  // loading and compiling take a while
             return new PyEstimator{vkpose::Estimator(model, s), {}};
           }),
           py::arg("model"), py::kw_only(), py::arg("device") = "", py::arg("precision") = "auto", py::arg("seed") = 0,
           py::arg("fit") = "auto", py::arg("crop") = py::none(), py::arg("device_memory_mib") = 0, py::arg("refine") = "icp",
           py::arg("tuning") = py::none(),
           "fit: how another image size is mapped onto the model's input, \"auto\" (from the model's geometry: a "
           "window model searches a larger frame for the object), \"resize\" (cover, centre crop) or \"crop\" (one "
           "window, centred or at crop=(x, y)); device_memory_mib: a device-memory budget (0: the device's); refine: "
           "\"icp\" (refine and verify against the model's surfaces, where it has them) or \"none\"; tuning: a "
           "tuning file of `vkpose tune` (None: the default file, \"\": none, the kernel rules)")
      .def("estimate", &estimate, py::arg("depth"), py::arg("intrinsics"), py::kw_only(),
           py::arg("depth_scale_mm") = py::none(), py::arg("color") = py::none(),
           "poses of the model's objects: depth uint16 (depth_scale_mm per unit) or float32 metres; "
           "intrinsics (fx, fy, cx, cy) in pixels; color: (height, width, 3) uint8 RGB, colour models only")
      .def("model_input", &model_input, py::arg("depth"), py::arg("intrinsics"), py::kw_only(),
           py::arg("color") = py::none(),
           "(depth, intrinsics[, color]) as the network sees them: the frame mapped to the model's input size")
      .def_property_readonly("device", [](PyEstimator& e) { return e.estimator.device_name(); })
      .def_property_readonly("tuning", [](PyEstimator& e) { return e.estimator.tuning_report(); })
      .def_property_readonly("input_size", [](PyEstimator& e) {
        return std::make_tuple(e.estimator.model().input_width, e.estimator.model().input_height);
      })
      .def_property_readonly("objects", [](PyEstimator& e) { return e.estimator.model().objects; })
      .def_property_readonly("color_input", [](PyEstimator& e) { return e.estimator.model().color_input; },
                             "True for models trained on colour: estimate() needs color=");
}

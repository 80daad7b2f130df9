# What the build makes besides the library and the vkpose CLI. All ON here so that CI (.ci/run ->
# tools/setup.sh) builds and tests everything; the library alone needs neither GoogleTest nor
# Google Benchmark:  cmake -S . -B b -DVKPOSE_BUILD_TESTS=OFF -DVKPOSE_BUILD_BENCHMARKS=OFF
option(VKPOSE_BUILD_TESTS "GoogleTests, CLI and package tests (needs GoogleTest, the tools, the Python module)" ON)
option(VKPOSE_BUILD_BENCHMARKS "build/tools/bench (needs Google Benchmark and OpenMP)" ON)
option(VKPOSE_BUILD_TOOLS "build/tools/render_scene and the other tools/<name>/ executables" ON)
option(VKPOSE_BUILD_PYTHON "the Python module vkpose (needs pybind11-dev and python3-dev)" ON)
# A cross build (tools/build_arm64.sh) builds vkpose_tests and the tools without the Python module:
# its tests run under qemu from the native build (cmake/arm64_tests.cmake), not from its own CTest.
if(VKPOSE_BUILD_TESTS AND NOT (VKPOSE_BUILD_TOOLS AND (VKPOSE_BUILD_PYTHON OR CMAKE_CROSSCOMPILING)))
  message(FATAL_ERROR "VKPOSE_BUILD_TESTS needs VKPOSE_BUILD_TOOLS and VKPOSE_BUILD_PYTHON (the tests run them)")
endif()

# Floating-point contraction: GCC fuses a*b+c into one FMA by default wherever the target has
# FMA, which is every arm64 CPU (on x86-64 only code built for x86-64-v3). vkpose's CPU stages and
# the tests' CPU references are written for separately rounded operations, as the shaders run
# them (lavapipe: no_fma_contraction); fused on arm64, the float32 KNN reference ordered equally
# distant points differently from the GPU (VkTest.KnnMatchesReferenceOnRandomPoints). Off on
# arm64, the CPU results are those of the amd64 build.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|AARCH64|ARM64)$")
  add_compile_options(-ffp-contract=off)
endif()

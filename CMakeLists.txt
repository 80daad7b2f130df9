cmake_minimum_required(VERSION 3.25)
project(vkpose VERSION 0.5.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers -Wno-restrict)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the static libraries also go into the Python module
include(cmake/options.cmake)

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_program(SPIRV_VAL spirv-val REQUIRED)
set(VKPOSE_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's torch and numpy")

include(cmake/shaders.cmake)

# ---- the layers, each a static library linking only the one below (docs/ARCHITECTURE.md):
# vkpose_base (core/) <- vkpose_engine (engine/) <- vkpose_models (models/) <- vkpose_pipeline
# (src/ but api, cli, python) <- vkpose_library (src/api, cmake/library.cmake) <- the CLI and
# the Python module. tests/package/layering.py checks the links, the symbols and the includes.
# core: errors, JSON, strict numbers, file checks, clock, the worker pool, the model's
# configuration and objects; no Vulkan.
file(GLOB VKPOSE_BASE_SOURCES CONFIGURE_DEPENDS core/*.cpp)
add_library(vkpose_base STATIC ${VKPOSE_BASE_SOURCES})
target_include_directories(vkpose_base PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(vkpose_base PUBLIC Threads::Threads)

# engine: the Vulkan runtime and its ops; knows nothing about SwinDePose.
file(GLOB VKPOSE_ENGINE_SOURCES CONFIGURE_DEPENDS engine/*.cpp engine/ops/*.cpp)
add_library(vkpose_engine STATIC ${VKPOSE_ENGINE_SOURCES} ${VKPOSE_SHADER_CPP})
target_link_libraries(vkpose_engine PUBLIC vkpose_base Vulkan::Vulkan Threads::Threads)

# models: the network built from engine ops, and the model-file reader (models/format/).
file(GLOB_RECURSE VKPOSE_MODELS_SOURCES CONFIGURE_DEPENDS models/*.cpp)
add_library(vkpose_models STATIC ${VKPOSE_MODELS_SOURCES})
target_link_libraries(vkpose_models PUBLIC vkpose_engine)

# pipeline: the pose pipeline around the network (internal).
file(GLOB_RECURSE VKPOSE_PIPELINE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
list(FILTER VKPOSE_PIPELINE_SOURCES EXCLUDE REGEX ".*/src/(main\\.cpp|cli/.*|api/.*|python/.*)$")
add_library(vkpose_pipeline STATIC ${VKPOSE_PIPELINE_SOURCES})
target_link_libraries(vkpose_pipeline PUBLIC vkpose_models Eigen3::Eigen ${OpenCV_LIBS})
target_include_directories(vkpose_pipeline PUBLIC ${OpenCV_INCLUDE_DIRS})

include(cmake/library.cmake)  # vkpose_library (vkpose::vkpose), the vkpose CLI, the Python module

# ---- tests (every test, C++ and Python, is registered with CTest) -------------------------
if(VKPOSE_BUILD_TESTS)
find_package(GTest REQUIRED)
enable_testing()
include(GoogleTest)
file(GLOB_RECURSE VKPOSE_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
list(FILTER VKPOSE_TEST_SOURCES EXCLUDE REGEX ".*/tests/fuzz/.*")  # the sanitizer tree's (below)
add_executable(vkpose_tests ${VKPOSE_TEST_SOURCES})
target_link_libraries(vkpose_tests PRIVATE vkpose_library vkpose_cli GTest::gtest)
set(VKPOSE_GOLDEN_LM_DIR ${CMAKE_BINARY_DIR}/golden/lm)
target_compile_definitions(vkpose_tests PRIVATE
  VKPOSE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
  VKPOSE_GOLDEN_LM_DIR="${VKPOSE_GOLDEN_LM_DIR}")
# The full-size LineMod golden set (random 38 M-parameter weights, 480x640 frame) is too big to
# commit: the reference generates it first (about 30 s), then the parity tests read it.
add_test(NAME golden.lm COMMAND ${VKPOSE_PYTHON} weights_converter/verification/make_golden.py
         --config lm --seed 7 --out ${VKPOSE_GOLDEN_LM_DIR}
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(golden.lm PROPERTIES FIXTURES_SETUP golden_lm TIMEOUT 600)
# Image-branch goldens of the same weights at sizes that are not multiples of the window.
foreach(size 97x131 200x200)
  add_test(NAME golden.lm_image_${size} COMMAND ${VKPOSE_PYTHON} weights_converter/verification/image_golden.py
           ${VKPOSE_GOLDEN_LM_DIR}/model.pth.tar --size ${size} --source ${VKPOSE_GOLDEN_LM_DIR}/golden.safetensors
           --out ${VKPOSE_GOLDEN_LM_DIR}/image_${size}.safetensors
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(golden.lm_image_${size} PROPERTIES FIXTURES_REQUIRED golden_lm FIXTURES_SETUP golden_lm_image TIMEOUT 300)
endforeach()
# Every C++ test runs under the Khronos validation layer (tests/vk_test.cpp's main turns it on,
# and the pipeline cache off); any message fails the test. The image goldens need the LineMod
# set, so requiring them brings both.
gtest_discover_tests(vkpose_tests
  PROPERTIES FIXTURES_REQUIRED golden_lm_image
  DISCOVERY_TIMEOUT 60)

# The command line: device report, and the message when no Vulkan driver is installed.
add_test(NAME cli.info COMMAND vkpose info)
set_tests_properties(cli.info PROPERTIES PASS_REGULAR_EXPRESSION "selected device.*  driver: [^,]+, (Mesa )?[0-9]+[.][0-9]+[.][0-9]+")
add_test(NAME cli.info_model COMMAND vkpose info --model ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/model.vkpw)
set_tests_properties(cli.info_model PROPERTIES PASS_REGULAR_EXPRESSION "config 'tiny'.*parameters")
add_test(NAME cli.info_bad_model COMMAND vkpose info --model ${CMAKE_CURRENT_SOURCE_DIR}/README.md)
set_tests_properties(cli.info_bad_model PROPERTIES PASS_REGULAR_EXPRESSION "README.md: header length")
add_test(NAME cli.no_vulkan_device COMMAND vkpose info)
set_tests_properties(cli.no_vulkan_device PROPERTIES ENVIRONMENT "VK_ICD_FILENAMES=/nonexistent/icd.json"
                     PASS_REGULAR_EXPRESSION "no Vulkan device found.*mesa-vulkan-drivers")

# The README's first command on the bundled example, and one-line errors for bad input.
set(VKPOSE_EXAMPLE ${CMAKE_CURRENT_SOURCE_DIR}/examples/ape)
add_test(NAME repo.self_contained COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/self_contained.sh
         ${CMAKE_CURRENT_SOURCE_DIR})
# The documents' generated parts: the architecture picture from its text source, and the
# README's tables from the recorded eval and bench runs in tools/readme_tables/runs/.
add_test(NAME docs.architecture_svg COMMAND ${VKPOSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs/test_architecture_svg.py)
add_test(NAME docs.readme_tables COMMAND ${VKPOSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/readme_tables/test_readme_tables.py)
add_test(NAME cli.estimate_example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/estimate_example.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${CMAKE_BINARY_DIR})
add_test(NAME cli.tune COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/tune.sh $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE})
foreach(mode depth tty)  # one JSON line per frame; the progress bar only on a terminal
  add_test(NAME cli.estimate_stream.${mode} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/estimate_stream.sh
           $<TARGET_FILE:vkpose> ${mode} ${VKPOSE_EXAMPLE})
endforeach()
add_test(NAME cli.bench_overlap COMMAND $<TARGET_FILE:vkpose> bench --model ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/model.vkpw
         --depth ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/depth.png --camera ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/camera.json --frames 2)
set_tests_properties(cli.bench_overlap PROPERTIES PASS_REGULAR_EXPRESSION "driver: [^,]+, (Mesa )?[0-9]+[.][0-9]+[.][0-9]+.*one frame after another: [0-9.]+ frames/s.*overlapped.*: [0-9.]+ frames/s")
# The ratio against the PyTorch reference on the same frame, timed before and after vkpose's frames
# (tiny model, its checkpoint; ~60 s).
add_test(NAME cli.bench_compare_pytorch COMMAND $<TARGET_FILE:vkpose> bench --model ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/model.vkpw
         --depth ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/depth.png --camera ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/camera.json
         --frames 1 --compare-pytorch ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny/model.pth.tar)
# The two OpenBLAS variables set here must not reach the reference's process.
set_tests_properties(cli.bench_compare_pytorch PROPERTIES TIMEOUT 300
  ENVIRONMENT "OPENBLAS_CORETYPE=Prescott;OPENBLAS_L2_SIZE=262144" PASS_REGULAR_EXPRESSION
  "start-up: estimator created in [0-9]+ ms.*before vkpose's frames, PyTorch .*OPENBLAS_CORETYPE, OPENBLAS_L2_SIZE unset.*forward pass: [0-9.]+ ms.*image branch.*point branch.*heads.*after them, PyTorch .*OPENBLAS_CORETYPE, OPENBLAS_L2_SIZE unset.*forward pass: [0-9.]+ ms.*mean of [0-9.]+ before and [0-9.]+ after.*ratio \\(vkpose / PyTorch\\): [0-9]+[.][0-9]+ on .+, driver [^,]+, (Mesa )?[0-9]+[.][0-9]+[.][0-9]+")
add_test(NAME cli.example_accuracy COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/example_accuracy.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data)
# Whole frames the model has not seen (and frames without its object), and the real sensor frames
# (none shows the ape): proposals, refinement and verification, not a window placed by hand.
add_test(NAME cli.whole_frames COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/whole_frames.sh
         $<TARGET_FILE:vkpose> ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME cli.real_frames_absent COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/real_frames_absent.sh
         $<TARGET_FILE:vkpose> ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli.whole_frames cli.real_frames_absent PROPERTIES TIMEOUT 600 ENVIRONMENT "VKPOSE_VALIDATION=1")
foreach(case missing_depth missing_model eight_bit_png colour_png malformed_camera camera_size_mismatch
             all_zero_depth bad_camera_values unknown_option truncated_model)
  add_test(NAME cli.error.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/expect_error.sh
           $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${case})
endforeach()
# Hostile input (tests/cli/hostile_input.sh): model metadata, container rules, honest exit codes,
# non-regular files, strict numbers and options.
foreach(case config_fill_max_depth_nan config_fill_max_depth_huge config_meanshift_bw_zero config_meanshift_bw_inf
             config_meanshift_bw_nan config_depths_huge config_dataset_unknown object_keypoint_nan object_diameter_zero
             json_escaped_name container_misaligned container_missing_key verify_checksum verify_no_checksum
             stdout_full_info stdout_closed_score stdout_full_estimate results_directory results_dev_zero results_empty
             results_header_only results_trailing_comma results_hex overlay_is_input dump_out_is_model model_fifo
             depth_fifo camera_directory depth_50_pixels depth_399_pixels depth_65m depth_tiff depth_dicom depth_wrong_size camera_fx_huge camera_name_too_long
             camera_hex camera_trailing_comma camera_json_hex depth_scale_trailing seed_negative seed_2_32 seed_fraction
             repeated_option repeated_option_score help)
  add_test(NAME cli.hostile.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/hostile_input.sh
           $<TARGET_FILE:vkpose> ${CMAKE_CURRENT_SOURCE_DIR} ${case})
endforeach()
add_test(NAME cli.eval_rendered COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/eval_rendered.sh
         $<TARGET_FILE:vkpose> $<TARGET_FILE:render_scene> ${CMAKE_CURRENT_SOURCE_DIR}/tests/data ${VKPOSE_EXAMPLE}/model.vkpw)
set_tests_properties(cli.eval_rendered PROPERTIES TIMEOUT 600)
# End-to-end parity through the command line: vkpose dump against the reference's golden
# tensors, every stage from the filled depth to the poses (weights_converter/verification/verify.py).
add_test(NAME cli.verify_tiny COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py
         --golden tests/data/tiny --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME cli.verify_lm COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py
         --golden ${VKPOSE_GOLDEN_LM_DIR} --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# ...inside a 512 MiB device budget (the parity of every stage, dump outputs included).
set_tests_properties(cli.verify_lm PROPERTIES FIXTURES_REQUIRED golden_lm TIMEOUT 900 ENVIRONMENT "VKPOSE_DEVICE_MEMORY_MIB=512")
# fp16 storage (--precision fp16): every stage against tolerances derived from the reference run
# with fp16 storage emulated, which must reject the same emulation in bfloat16 (verify.py); tiny
# here and under every device profile, LineMod within a 256 MiB budget.
add_test(NAME cli.verify_tiny_fp16 COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py --precision fp16
         --golden tests/data/tiny --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME cli.fp16_file COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/fp16_file.sh $<TARGET_FILE:vkpose>
         ${VKPOSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/tiny)
add_test(NAME cli.verify_lm_fp16 COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py --precision fp16
         --golden ${VKPOSE_GOLDEN_LM_DIR} --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli.verify_lm_fp16 PROPERTIES FIXTURES_REQUIRED golden_lm TIMEOUT 900 ENVIRONMENT "VKPOSE_DEVICE_MEMORY_MIB=256")
# The LineMod model inside device-memory budgets: Winograd dropped when it does not fit,
# fp16 storage when fp32 does not fit, a clear refusal when nothing does (about 2 minutes).
add_test(NAME cli.memory_budget COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/memory_budget.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_GOLDEN_LM_DIR})
set_tests_properties(cli.memory_budget PROPERTIES FIXTURES_REQUIRED golden_lm TIMEOUT 900)
# vkpose info --memory: the model built on the device, its memory figures.
add_test(NAME cli.info_memory COMMAND $<TARGET_FILE:vkpose> info --model ${VKPOSE_EXAMPLE}/model.vkpw --memory)
set_tests_properties(cli.info_memory PROPERTIES PASS_REGULAR_EXPRESSION
  "device memory \\(fp32 storage\\): weights [0-9.]+ MiB \\(UPerHead 3x3 convolutions Winograd\\), activation arena [0-9.]+ MiB.*peak [0-9.]+ MiB.*staging peak [0-9.]+ MiB, process peak RSS [0-9.]+ MiB")
# The colour path (image_modality rgb, the released YCB-Video loader): a tiny golden set made at
# test time, its parity, and the errors around the colour image and replayed indices.
set(VKPOSE_GOLDEN_RGB_DIR ${CMAKE_BINARY_DIR}/golden/tiny_rgb)
add_test(NAME golden.tiny_rgb COMMAND ${VKPOSE_PYTHON} weights_converter/verification/make_golden.py
         --config tiny_rgb --seed 0 --out ${VKPOSE_GOLDEN_RGB_DIR} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(golden.tiny_rgb PROPERTIES FIXTURES_SETUP golden_tiny_rgb)
add_test(NAME cli.verify_tiny_rgb COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py
         --golden ${VKPOSE_GOLDEN_RGB_DIR} --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME cli.verify_tiny_rgb_fp16 COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py --precision fp16
         --golden ${VKPOSE_GOLDEN_RGB_DIR} --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli.verify_tiny_rgb cli.verify_tiny_rgb_fp16 PROPERTIES FIXTURES_REQUIRED golden_tiny_rgb)
# Colour frames through the stream and the benchmark (one --color per depth frame).
add_test(NAME cli.estimate_stream.color COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/estimate_stream.sh
         $<TARGET_FILE:vkpose> color ${VKPOSE_GOLDEN_RGB_DIR})
add_test(NAME cli.bench_color COMMAND $<TARGET_FILE:vkpose> bench --model ${VKPOSE_GOLDEN_RGB_DIR}/model.vkpw
         --depth ${VKPOSE_GOLDEN_RGB_DIR}/depth.png --camera ${VKPOSE_GOLDEN_RGB_DIR}/camera.json
         --color ${VKPOSE_GOLDEN_RGB_DIR}/color.png --frames 2)
set_tests_properties(cli.bench_color PROPERTIES PASS_REGULAR_EXPRESSION "one frame after another: [0-9.]+ frames/s.*overlapped.*: [0-9.]+ frames/s")
set_tests_properties(cli.estimate_stream.color cli.bench_color PROPERTIES FIXTURES_REQUIRED golden_tiny_rgb)
foreach(case color_missing color_not_used color_wrong_size color_not_colour indices_missing_tensor
             indices_out_of_range indices_wrong_dtype angles_wrong_dtype angles_colour_model)
  add_test(NAME cli.input_error.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/expect_input_error.sh
           $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${VKPOSE_GOLDEN_RGB_DIR} ${case})
  set_tests_properties(cli.input_error.${case} PROPERTIES FIXTURES_REQUIRED golden_tiny_rgb)
endforeach()
# verify.py on real sensor frames with random official-layout checkpoints of both configurations
# (LineMod on the normal-angle image; YCB-Video on angles, and on colour where the frame has it).
# Every frame runs once in the default suite; VKPOSE_EXTENDED_TESTS adds the other configuration
# of each (each LineMod-size run takes 1-3 minutes on 2 cores).
option(VKPOSE_EXTENDED_TESTS "also run verify.py on every real frame with both configurations" OFF)
set(VKPOSE_FRAME_kinect real/pcl_kinect_milk_scene/depth_mm.png 1 525,525,319.5,239.5)
set(VKPOSE_FRAME_ycbv ycbv/real_frames/000001-depth.png 0.1 1066.778,1067.487,312.9869,241.3109)
set(VKPOSE_FRAME_sr300 real/visp_castle_sr300/depth_raw_0000.png 0.124986647 476.053619,476.053497,311.484558,246.283234)
set(VKPOSE_FRAME_stereo real/pcl_stereo_table_mug/depth_0p1mm.png 0.1 964.3587,964.3586,319.8071,223.3641)
# ARGN: [UNCALIBRATED_SEED S] [COLOR_PNG] -- [verify.py options]; UNCALIBRATED_SEED: the checkpoint
# of that seed with its BatchNorm statistics left uncalibrated (test name suffix _uncalibrated).
function(vkpose_verify_real frame config input)
  cmake_parse_arguments(V "" "UNCALIBRATED_SEED" "" ${ARGN})
  list(GET VKPOSE_FRAME_${frame} 0 depth)
  list(GET VKPOSE_FRAME_${frame} 1 mm_per_unit)
  list(GET VKPOSE_FRAME_${frame} 2 camera)
  set(name cli.verify_real.${frame}_${config}_${input})
  set(env VKPOSE_VALIDATION=1)
  if(DEFINED V_UNCALIBRATED_SEED)
    string(APPEND name _uncalibrated)
    list(APPEND env VKPOSE_CHECKPOINT_SEED=${V_UNCALIBRATED_SEED} VKPOSE_CHECKPOINT_UNCALIBRATED=1)
  endif()
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/verify_real.sh $<TARGET_FILE:vkpose>
           ${config} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/${depth} ${mm_per_unit} ${camera} ${input} ${V_UNPARSED_ARGUMENTS})
  set_tests_properties(${name} PROPERTIES TIMEOUT 1200 ENVIRONMENT "${env}")
endfunction()
set(ycbv_color ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/ycbv/real_frames/000001-color.png)
vkpose_verify_real(kinect lm angles -- --object ape)
vkpose_verify_real(ycbv ycb rgb ${ycbv_color} --)
vkpose_verify_real(sr300 ycb angles --)
vkpose_verify_real(stereo lm angles -- --object ape)
if(VKPOSE_EXTENDED_TESTS)
  # Uncalibrated BatchNorm statistics amplify small input differences: on this frame 8 angle codes
  # of the engine's preprocessing differ by one from the reference's, and the network stages agree
  # only because verify.py feeds the network the reference's angle image (vkpose dump --angles).
  # Over 13 minutes on the 2-core CI machine: an extended test, not CI's.
  vkpose_verify_real(kinect lm angles UNCALIBRATED_SEED 31 -- --object ape)
  vkpose_verify_real(kinect ycb angles --)
  vkpose_verify_real(ycbv lm angles -- --object ape)
  vkpose_verify_real(ycbv ycb angles --)
  vkpose_verify_real(sr300 lm angles -- --object ape)
  vkpose_verify_real(stereo ycb angles --)
endif()

# Every device profile (engine/device_profiles.cpp) emulated on this device, under the validation
# layer with synchronisation validation: the tiny golden set's parity and the bundled example's
# pose, each as the profiled device would run them (its limits, kernel paths and work budget).
set(VKPOSE_DEVICE_PROFILES rpi4 rpi5 mali-g610 adreno-740 jetson-orin radv-rdna3 intel-anv)
foreach(profile ${VKPOSE_DEVICE_PROFILES})
  add_test(NAME cli.profile.${profile}.verify_tiny COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py
           --golden tests/data/tiny --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME cli.profile.${profile}.verify_tiny_fp16 COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py
           --precision fp16 --golden tests/data/tiny --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME cli.profile.${profile}.example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/device_profiles.sh
           $<TARGET_FILE:vkpose> example ${VKPOSE_EXAMPLE} ${profile})
  set_tests_properties(cli.profile.${profile}.verify_tiny cli.profile.${profile}.verify_tiny_fp16
                       cli.profile.${profile}.example PROPERTIES ENVIRONMENT "VKPOSE_DEVICE_PROFILE=${profile}")
endforeach()
# vulkan-1.1-minimum: SwinDePose cannot run within the specification's minimum limits: 4 storage
# buffers per stage are fewer than gather_points (7) and the storage-buffer GEMM (8) bind, and its
# 65,536 texels per texel buffer rule out the texel path at 480x640. The refusal is tested instead:
# one line naming the device profile, the kernel, the limit and both numbers.
add_test(NAME cli.profile.vulkan-1.1-minimum.refusal COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/device_profiles.sh
         $<TARGET_FILE:vkpose> refusal ${VKPOSE_EXAMPLE} vulkan-1.1-minimum)
foreach(mode list unknown)
  add_test(NAME cli.profile.${mode} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/device_profiles.sh
           $<TARGET_FILE:vkpose> ${mode})
endforeach()

include(cmake/device_tests.cmake)  # lavapipe at 256 and 512 bits, the device bundle
include(cmake/mesa25.cmake)  # a stated subset on Mesa 25.0.7's lavapipe (tools/fetch_lavapipe.sh)

# The command-line tests run under the validation layer too: vkpose fails (exit 3) when the
# layer reported anything.
get_property(vkpose_all_tests DIRECTORY PROPERTY TESTS)
foreach(t ${vkpose_all_tests})
  if(t MATCHES "^cli\\.")
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT "VKPOSE_VALIDATION=1")
  endif()
endforeach()

# ASan + UBSan tree of the CPU parts (tests/fuzz/CMakeLists.txt, clang): its unit tests, and each
# libFuzzer target for VKPOSE_FUZZ_SECONDS from the committed corpus (tests/fuzz/corpus/<name>).
find_program(VKPOSE_CLANGXX clang++-14 REQUIRED)
set(VKPOSE_FUZZ_SECONDS 20 CACHE STRING "seconds each fuzz target runs in ctest")
set(VKPOSE_SANITIZE_DIR ${CMAKE_BINARY_DIR}/sanitize)
add_test(NAME sanitize.build COMMAND bash -c "${CMAKE_COMMAND} -S tests/fuzz -B ${VKPOSE_SANITIZE_DIR} -G Ninja \
  -DCMAKE_CXX_COMPILER=${VKPOSE_CLANGXX} > /dev/null && \
  ${CMAKE_COMMAND} --build ${VKPOSE_SANITIZE_DIR}" WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(sanitize.build PROPERTIES FIXTURES_SETUP sanitize_tree TIMEOUT 1800)
# Left to the main build: the float parity tests against the reference (clang rounds the
# MeanShift sums differently in the last bits) and the three long BOP scoring runs (75 s in
# Release, over 10 min under ASan), whose code paths the other metric tests cover.
set(VKPOSE_SANITIZE_SKIP "PoseRecovery.MatchesReference*:FullWeights.*:BopMetrics.PerEstimateErrorsMatchBopToolkit:\
BopMetrics.Pvn3dAddAccuracyAndAucMatchGolden:BopMetrics.RecallsAndAverageRecallMatchBopToolkit")
add_test(NAME sanitize.unit_tests COMMAND ${VKPOSE_SANITIZE_DIR}/vkpose_cpu_tests --gtest_filter=-${VKPOSE_SANITIZE_SKIP})
set_tests_properties(sanitize.unit_tests PROPERTIES FIXTURES_REQUIRED sanitize_tree TIMEOUT 900
                     ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
add_test(NAME sanitize.leak_canary COMMAND ${VKPOSE_SANITIZE_DIR}/leak_canary)  # LeakSanitizer is on
set_tests_properties(sanitize.leak_canary PROPERTIES FIXTURES_REQUIRED sanitize_tree ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1"
                     PASS_REGULAR_EXPRESSION "LeakSanitizer: detected memory leaks")
# ThreadSanitizer tree (tests/thread_sanitizer/): the worker pool's unit tests; any race reported
# fails them.
set(VKPOSE_TSAN_DIR ${CMAKE_BINARY_DIR}/thread_sanitizer)
add_test(NAME sanitize.thread_build COMMAND bash -c "${CMAKE_COMMAND} -S tests/thread_sanitizer -B ${VKPOSE_TSAN_DIR} -G Ninja \
  -DCMAKE_CXX_COMPILER=${VKPOSE_CLANGXX} > /dev/null && ${CMAKE_COMMAND} --build ${VKPOSE_TSAN_DIR}"
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(sanitize.thread_build PROPERTIES FIXTURES_SETUP thread_sanitizer_tree TIMEOUT 600)
add_test(NAME sanitize.thread_unit_tests COMMAND ${VKPOSE_TSAN_DIR}/worker_pool_tests)
set_tests_properties(sanitize.thread_unit_tests PROPERTIES FIXTURES_REQUIRED thread_sanitizer_tree TIMEOUT 600
                     ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1")
file(GLOB VKPOSE_FUZZ_TARGETS CONFIGURE_DEPENDS tests/fuzz/fuzz_*.cpp)
foreach(src ${VKPOSE_FUZZ_TARGETS})
  get_filename_component(target ${src} NAME_WE)
  string(REPLACE "fuzz_" "" name ${target})
  add_test(NAME fuzz.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/run_fuzzer.sh ${VKPOSE_SANITIZE_DIR}/${target}
           ${name} ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz ${VKPOSE_FUZZ_SECONDS})
  set_tests_properties(fuzz.${name} PROPERTIES FIXTURES_REQUIRED sanitize_tree TIMEOUT 300)
endforeach()

# The weights_converter package's tests, next to what they test: tests/ for the shared modules,
# <sub-package>/tests/ for each sub-package.
file(GLOB VKPOSE_PY_TESTS CONFIGURE_DEPENDS weights_converter/tests/test_*.py weights_converter/*/tests/test_*.py)
foreach(py_test ${VKPOSE_PY_TESTS})
  get_filename_component(py_name ${py_test} NAME_WE)
  add_test(NAME python.${py_name} COMMAND ${VKPOSE_PYTHON} -m pytest -q -p no:cacheprovider ${py_test}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()

include(cmake/package_tests.cmake)  # the installed package: consumer, README snippets, Python, layering
include(cmake/robustness_tests.cmake)  # soak, injected faults, concurrent starts
endif()  # VKPOSE_BUILD_TESTS

# ---- tools: every tools/<name>/ with C++ sources (but bench) is one executable build/tools/<name>
if(VKPOSE_BUILD_TOOLS)
file(GLOB VKPOSE_TOOL_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/tools/*)
foreach(dir ${VKPOSE_TOOL_DIRS})
  get_filename_component(tool ${dir} NAME)
  file(GLOB tool_sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(IS_DIRECTORY ${dir} AND tool_sources AND NOT tool STREQUAL "bench")
    add_executable(${tool} ${tool_sources})
    set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
    target_link_libraries(${tool} PRIVATE vkpose_pipeline)
  endif()
endforeach()
endif()

# ---- benchmarks ---------------------------------------------------------------------------
if(VKPOSE_BUILD_BENCHMARKS)
find_package(benchmark REQUIRED)
file(GLOB VKPOSE_BENCH_SOURCES CONFIGURE_DEPENDS tools/bench/*.cpp)
add_executable(bench ${VKPOSE_BENCH_SOURCES})
set_target_properties(bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
find_package(OpenMP REQUIRED)
target_link_libraries(bench PRIVATE vkpose_pipeline benchmark::benchmark OpenMP::OpenMP_CXX)
# The Eigen baseline at full native speed, multi-threaded like lavapipe.
target_compile_definitions(bench PRIVATE VKPOSE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/data")
target_compile_options(bench PRIVATE -march=native -Wno-maybe-uninitialized)  # Eigen AVX-512 false positives
endif()  # VKPOSE_BUILD_BENCHMARKS

include(cmake/install.cmake)
include(cmake/packaging.cmake)  # Debian packages (cpack -G DEB), the arm64 cross build's tests

# Every test runs on the kernel rules, whatever tuning file the user's cache holds (the tests that
# tune name their own files; vkpose_tests' main sets the same for the C++ tests): a path under
# /dev/null, where no file can be read or written.
get_property(VKPOSE_ALL_TESTS DIRECTORY PROPERTY TESTS)
set_property(TEST ${VKPOSE_ALL_TESTS} APPEND PROPERTY ENVIRONMENT "VKPOSE_TUNING_FILE=/dev/null/no-tuning.json")

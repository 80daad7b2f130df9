cmake_minimum_required(VERSION 3.25)
project(vkpose LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers -Wno-restrict)

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_program(SPIRV_VAL spirv-val REQUIRED)
set(VKPOSE_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's torch and numpy")

include(cmake/shaders.cmake)

# ---- engine: the Vulkan runtime; knows nothing about SwinDePose ----------------------------
file(GLOB VKPOSE_ENGINE_SOURCES CONFIGURE_DEPENDS engine/*.cpp engine/ops/*.cpp)
add_library(vkpose_engine STATIC ${VKPOSE_ENGINE_SOURCES} ${VKPOSE_SHADER_CPP})
target_include_directories(vkpose_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vkpose_engine PUBLIC Vulkan::Vulkan Threads::Threads)

# ---- models and the pose pipeline ----------------------------------------------------------
file(GLOB_RECURSE VKPOSE_CORE_SOURCES CONFIGURE_DEPENDS models/*.cpp src/*.cpp)
list(FILTER VKPOSE_CORE_SOURCES EXCLUDE REGEX ".*/src/main\\.cpp$")
add_library(vkpose_core STATIC ${VKPOSE_CORE_SOURCES})
target_link_libraries(vkpose_core PUBLIC vkpose_engine Eigen3::Eigen ${OpenCV_LIBS})
target_include_directories(vkpose_core PUBLIC ${OpenCV_INCLUDE_DIRS})

add_executable(vkpose src/main.cpp)
target_link_libraries(vkpose PRIVATE vkpose_core)

# ---- tests (every test, C++ and Python, is registered with CTest) -------------------------
enable_testing()
include(GoogleTest)
file(GLOB_RECURSE VKPOSE_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
add_executable(vkpose_tests ${VKPOSE_TEST_SOURCES})
target_link_libraries(vkpose_tests PRIVATE vkpose_core GTest::gtest)
set(VKPOSE_GOLDEN_LM_DIR ${CMAKE_BINARY_DIR}/golden/lm)
target_compile_definitions(vkpose_tests PRIVATE
  VKPOSE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
  VKPOSE_GOLDEN_LM_DIR="${VKPOSE_GOLDEN_LM_DIR}")
# The full-size LineMod golden set (random 38 M-parameter weights, 480x640 frame) is too big to
# commit: the reference generates it first (about 30 s), then the parity tests read it.
add_test(NAME golden.lm COMMAND ${VKPOSE_PYTHON} weights_converter/make_golden.py
         --config lm --seed 7 --out ${VKPOSE_GOLDEN_LM_DIR}
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(golden.lm PROPERTIES FIXTURES_SETUP golden_lm TIMEOUT 600)
# Image-branch goldens of the same weights at sizes that are not multiples of the window.
foreach(size 97x131 200x200)
  add_test(NAME golden.lm_image_${size} COMMAND ${VKPOSE_PYTHON} weights_converter/image_golden.py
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
set_tests_properties(cli.info PROPERTIES PASS_REGULAR_EXPRESSION "selected device")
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
add_test(NAME cli.estimate_example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/estimate_example.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${CMAKE_BINARY_DIR})
add_test(NAME cli.example_accuracy COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/example_accuracy.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data)
foreach(case missing_depth missing_model eight_bit_png colour_png malformed_camera camera_size_mismatch
             all_zero_depth bad_camera_values unknown_option truncated_model)
  add_test(NAME cli.error.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/expect_error.sh
           $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${case})
endforeach()
add_test(NAME cli.eval_rendered COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/eval_rendered.sh
         $<TARGET_FILE:vkpose> $<TARGET_FILE:render_scene> ${CMAKE_CURRENT_SOURCE_DIR}/tests/data ${VKPOSE_EXAMPLE}/model.vkpw)
set_tests_properties(cli.eval_rendered PROPERTIES TIMEOUT 600)
# End-to-end parity through the command line: vkpose dump against the reference's golden
# tensors, every stage from the filled depth to the poses (weights_converter/verify.py).
add_test(NAME cli.verify_tiny COMMAND ${VKPOSE_PYTHON} weights_converter/verify.py
         --golden tests/data/tiny --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME cli.verify_lm COMMAND ${VKPOSE_PYTHON} weights_converter/verify.py
         --golden ${VKPOSE_GOLDEN_LM_DIR} --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli.verify_lm PROPERTIES FIXTURES_REQUIRED golden_lm TIMEOUT 900)

# The command-line tests run under the validation layer too: vkpose fails (exit 3) when the
# layer reported anything.
get_property(vkpose_all_tests DIRECTORY PROPERTY TESTS)
foreach(t ${vkpose_all_tests})
  if(t MATCHES "^cli\\.")
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT "VKPOSE_VALIDATION=1")
  endif()
endforeach()

file(GLOB VKPOSE_PY_TESTS CONFIGURE_DEPENDS weights_converter/tests/test_*.py)
foreach(py_test ${VKPOSE_PY_TESTS})
  get_filename_component(py_name ${py_test} NAME_WE)
  add_test(NAME python.${py_name} COMMAND ${VKPOSE_PYTHON} ${py_test}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()

# ---- tools: every tools/<name>/ with C++ sources (but bench) is one executable build/tools/<name>
file(GLOB VKPOSE_TOOL_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/tools/*)
foreach(dir ${VKPOSE_TOOL_DIRS})
  get_filename_component(tool ${dir} NAME)
  file(GLOB tool_sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(IS_DIRECTORY ${dir} AND tool_sources AND NOT tool STREQUAL "bench")
    add_executable(${tool} ${tool_sources})
    set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
    target_link_libraries(${tool} PRIVATE vkpose_core)
  endif()
endforeach()

# ---- benchmarks ---------------------------------------------------------------------------
file(GLOB VKPOSE_BENCH_SOURCES CONFIGURE_DEPENDS tools/bench/*.cpp)
add_executable(bench ${VKPOSE_BENCH_SOURCES})
set_target_properties(bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
find_package(OpenMP REQUIRED)
target_link_libraries(bench PRIVATE vkpose_core benchmark::benchmark OpenMP::OpenMP_CXX)
# The Eigen baseline at full native speed, multi-threaded like lavapipe.
target_compile_definitions(bench PRIVATE VKPOSE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/data")
target_compile_options(bench PRIVATE -march=native -Wno-maybe-uninitialized)  # Eigen AVX-512 false positives

# The CPU parts of vkpose built with clang, AddressSanitizer and UndefinedBehaviorSanitizer: their
# unit tests (vkpose_cpu_tests) and the libFuzzer targets fuzz_<name> (one per fuzz_<name>.cpp).
# The main build's CTest configures, builds and runs this tree (sanitize.* and fuzz.* tests):
#   cmake -S tests/fuzz -B build/sanitize -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
cmake_minimum_required(VERSION 3.25)
project(vkpose_sanitize VERSION 0.0.0 LANGUAGES CXX)  # a version for vkpose/version.h only
include(${CMAKE_CURRENT_SOURCE_DIR}/../../cmake/clang_test_tree.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Threads REQUIRED)

set(VKPOSE_SAN -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(-Wall -Wno-unknown-warning-option -Wno-unused-parameter ${VKPOSE_SAN})
add_link_options(${VKPOSE_SAN})

# Everything that runs on the CPU (no engine graph, no Vulkan device): core/, the model-file
# reader, the CPU parts of src/.
file(GLOB VKPOSE_CPU_SOURCES CONFIGURE_DEPENDS
     ${VKPOSE_ROOT}/core/*.cpp ${VKPOSE_ROOT}/models/format/*.cpp ${VKPOSE_ROOT}/src/io/*.cpp ${VKPOSE_ROOT}/src/pose/*.cpp ${VKPOSE_ROOT}/src/metrics/*.cpp
     ${VKPOSE_ROOT}/src/scene/*.cpp ${VKPOSE_ROOT}/src/proposals/*.cpp ${VKPOSE_ROOT}/src/refine/*.cpp ${VKPOSE_ROOT}/src/verify/*.cpp)
list(APPEND VKPOSE_CPU_SOURCES ${VKPOSE_ROOT}/src/preprocess/depth_fill.cpp ${VKPOSE_ROOT}/src/preprocess/point_selection.cpp
     ${VKPOSE_ROOT}/src/cli/options.cpp ${VKPOSE_ROOT}/src/cli/score.cpp ${VKPOSE_ROOT}/engine/half.cpp ${VKPOSE_ROOT}/engine/tensor.cpp
     ${VKPOSE_ROOT}/engine/kernel_preferences.cpp ${VKPOSE_ROOT}/engine/tuning_file.cpp ${VKPOSE_ROOT}/engine/cache_folder.cpp
     ${VKPOSE_ROOT}/src/api/bop_score.cpp)  # what the two commands use of the API
list(FILTER VKPOSE_CPU_SOURCES EXCLUDE REGEX ".*/src/main\\.cpp$")
add_library(vkpose_cpu STATIC ${VKPOSE_CPU_SOURCES})
target_compile_options(vkpose_cpu PRIVATE -fsanitize=fuzzer-no-link)  # coverage for the fuzzers
configure_file(${VKPOSE_ROOT}/src/api/version.h.in ${CMAKE_BINARY_DIR}/generated/include/vkpose/version.h @ONLY)
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/generated/include/vkpose/error.h CONTENT "#include \"core/error.h\"\n")  # as cmake/library.cmake
target_include_directories(vkpose_cpu PUBLIC ${VKPOSE_ROOT} ${VKPOSE_ROOT}/src/api/include ${CMAKE_BINARY_DIR}/generated/include
                           ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vkpose_cpu PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads)

# The unit tests of those parts.
set(VKPOSE_CPU_TESTS test_container_rules test_metrics_bop test_model_validation test_output_writes test_pose_guards test_pose_mean_shift
    test_pose_recovery test_render_scene test_strict_input test_weights_file test_object_proposals test_surface_icp test_depth_agreement
    test_worker_pool)
set(cpu_test_sources ${VKPOSE_ROOT}/tests/reference_pose.cpp ${VKPOSE_ROOT}/tests/surface_sampling.cpp ${VKPOSE_ROOT}/tests/test_data.cpp)
foreach(t ${VKPOSE_CPU_TESTS})
  list(APPEND cpu_test_sources ${VKPOSE_ROOT}/tests/${t}.cpp)
endforeach()
add_executable(vkpose_cpu_tests ${cpu_test_sources})
target_link_libraries(vkpose_cpu_tests PRIVATE vkpose_cpu GTest::gtest GTest::gtest_main)
# The LineMod golden tests are skipped in this tree (CMakeLists.txt, VKPOSE_SANITIZE_SKIP).
target_compile_definitions(vkpose_cpu_tests PRIVATE VKPOSE_TEST_DATA_DIR="${VKPOSE_ROOT}/tests/data"
                           VKPOSE_GOLDEN_LM_DIR="${VKPOSE_ROOT}/build/golden/lm")

# A program that leaks on purpose: LeakSanitizer must report it (CTest sanitize.leak_canary).
add_executable(leak_canary ${CMAKE_CURRENT_SOURCE_DIR}/leak_canary.cpp)

# One libFuzzer binary per fuzz_<name>.cpp.
file(GLOB VKPOSE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${VKPOSE_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE vkpose_cpu)
endforeach()

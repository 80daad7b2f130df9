# The worker pool's unit tests built with clang and ThreadSanitizer (the ASan tree, tests/fuzz/,
# cannot check threads for races: the two sanitizers do not combine). The main build's CTest
# configures, builds and runs it (sanitize.thread_build, sanitize.thread_unit_tests):
#   cmake -S tests/thread_sanitizer -B build/thread_sanitizer -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
cmake_minimum_required(VERSION 3.25)
project(vkpose_thread_sanitizer LANGUAGES CXX)
include(${CMAKE_CURRENT_SOURCE_DIR}/../../cmake/clang_test_tree.cmake)

find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

set(VKPOSE_TSAN -fsanitize=thread -fno-omit-frame-pointer)
add_executable(worker_pool_tests ${VKPOSE_ROOT}/core/worker_pool.cpp ${VKPOSE_ROOT}/tests/test_worker_pool.cpp)
target_compile_options(worker_pool_tests PRIVATE -Wall ${VKPOSE_TSAN})
target_link_options(worker_pool_tests PRIVATE ${VKPOSE_TSAN})
target_include_directories(worker_pool_tests PRIVATE ${VKPOSE_ROOT})
target_link_libraries(worker_pool_tests PRIVATE GTest::gtest GTest::gtest_main Threads::Threads)

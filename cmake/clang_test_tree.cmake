# What the clang-built sanitizer trees (tests/fuzz, tests/thread_sanitizer) share, included right
# after their project(): C++20, clang (the sanitizers and libFuzzer are clang's), RelWithDebInfo
# unless a build type is given, and VKPOSE_ROOT, the repository's root.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "${CMAKE_CURRENT_SOURCE_DIR} is built with clang: -DCMAKE_CXX_COMPILER=clang++-14")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
get_filename_component(VKPOSE_ROOT ${CMAKE_CURRENT_LIST_DIR}/.. ABSOLUTE)

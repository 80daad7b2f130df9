# The public library (installed as vkpose::vkpose, headers <vkpose/...>), the vkpose CLI on top of
# it, and the Python module. Included from the top-level CMakeLists.txt after vkpose_pipeline.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/api/version.h.in ${CMAKE_BINARY_DIR}/generated/include/vkpose/version.h @ONLY)
# <vkpose/error.h> is core/error.h (cmake/install.cmake installs it under that name); in the build
# tree a one-line header forwards to it, so that one definition serves both.
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/generated/build_include/vkpose/error.h CONTENT "#include \"core/error.h\"\n")
file(GLOB VKPOSE_API_SOURCES CONFIGURE_DEPENDS src/api/*.cpp)
add_library(vkpose_library STATIC ${VKPOSE_API_SOURCES})
set_target_properties(vkpose_library PROPERTIES OUTPUT_NAME vkpose EXPORT_NAME vkpose)
target_include_directories(vkpose_library PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src/api/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated/build_include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(vkpose_library PUBLIC vkpose_pipeline)

# The commands of the CLI, a library of their own so that the tests can reach options/score. They
# include the public headers and core/ (strict numbers, the clock), nothing else of the library.
file(GLOB VKPOSE_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_library(vkpose_cli STATIC ${VKPOSE_CLI_SOURCES})
target_link_libraries(vkpose_cli PUBLIC vkpose_library)
# vkpose bench --compare-pytorch runs the source tree's reference (--python, --pytorch-script override).
target_compile_definitions(vkpose_cli PRIVATE VKPOSE_PYTHON="${VKPOSE_PYTHON}"
  VKPOSE_BENCH_REFERENCE="${CMAKE_CURRENT_SOURCE_DIR}/weights_converter/verification/bench_reference.py")
add_executable(vkpose src/main.cpp)
target_link_libraries(vkpose PRIVATE vkpose_cli)

if(VKPOSE_BUILD_PYTHON)
  # Debian's pybind11 with Debian's python3 (the one that has numpy).
  set(PYTHON_EXECUTABLE ${VKPOSE_PYTHON})
  find_package(pybind11 2.6 REQUIRED CONFIG)
  pybind11_add_module(vkpose_python src/python/vkpose_module.cpp)
  # build/python/vkpose.<abi>.so: `PYTHONPATH=build/python python3 -c "import vkpose"`
  set_target_properties(vkpose_python PROPERTIES OUTPUT_NAME vkpose LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_link_libraries(vkpose_python PRIVATE vkpose_library)
endif()

# Debian packages with CPack: `cpack -G DEB` in a build tree (native: vkpose_<version>_amd64.deb;
# the arm64 cross tree of tools/build_arm64.sh: vkpose_<version>_arm64.deb). One package holds what
# cmake/install.cmake installs under /usr: the vkpose CLI, the static libraries, the <vkpose/...>
# headers, the CMake package and (where it is built) the Python module. Depends are computed by
# dpkg-shlibdeps from the binaries (for arm64 against the sysroot's packages: tools/build_arm64.sh
# runs cpack with DPKG_ADMINDIR naming a dpkg database made from them), plus python3/python3-numpy
# for the Python module. Included last from the top-level CMakeLists.txt.

# In a sysroot build the include directories that the installed CMake package exports must be the
# board's (/usr/include/opencv4), not the sysroot's path on the build machine.
if(CMAKE_SYSROOT)
  foreach(target vkpose_pipeline)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    set(fixed)
    foreach(dir ${dirs})
      string(FIND "${dir}" "${CMAKE_SYSROOT}/" at)
      if(at EQUAL 0)
        string(LENGTH "${CMAKE_SYSROOT}" n)
        string(SUBSTRING "${dir}" ${n} -1 on_board)
        list(APPEND fixed "$<BUILD_INTERFACE:${dir}>" "$<INSTALL_INTERFACE:${on_board}>")
      else()
        list(APPEND fixed "${dir}")
      endif()
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
  endforeach()
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME vkpose)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "vkpose")
set(VKPOSE_PACKAGE_MAINTAINER "vkpose maintainers <vkpose@localhost>" CACHE STRING
    "the packages' Maintainer field (the default's host is a placeholder: lintian override)")
set(CPACK_PACKAGE_CONTACT "${VKPOSE_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "6D object pose estimation (SwinDePose) on Vulkan compute")
set(CPACK_PACKAGE_DESCRIPTION "vkpose runs SwinDePose, depth-only 6D object pose estimation, in
Vulkan compute shaders on any Vulkan 1.1 device: desktop and embedded GPUs or
Mesa's lavapipe on a CPU, without PyTorch or CUDA at run time.
.
This package holds the vkpose command line program, the static library with its
headers and CMake package (find_package(vkpose)), and the Python module.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # vkpose_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
set(CPACK_STRIP_FILES ON)  # the CLI and the Python module (the static libraries stay as built)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
endif()  # otherwise CPack asks dpkg --print-architecture
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
if(CMAKE_SYSROOT)  # the libraries dpkg-shlibdeps looks for are the sysroot's
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS
      ${CMAKE_SYSROOT}/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} ${CMAKE_SYSROOT}/lib/${CMAKE_LIBRARY_ARCHITECTURE})
endif()
set(vkpose_depends)
if(VKPOSE_BUILD_PYTHON)
  # pybind11's module links no libpython: the interpreter and numpy are what it needs.
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_FOUND)
    math(EXPR next_minor "${Python3_VERSION_MINOR} + 1")
    list(APPEND vkpose_depends "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR})"
         "python3 (<< ${Python3_VERSION_MAJOR}.${next_minor})")
  else()
    list(APPEND vkpose_depends python3)
  endif()
  list(APPEND vkpose_depends python3-numpy)
endif()
string(REPLACE ";" ", " CPACK_DEBIAN_PACKAGE_DEPENDS "${vkpose_depends}")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS mesa-vulkan-drivers)  # lavapipe where the board has no Vulkan GPU driver
# What dpkg needs besides the files: the copyright file and the lintian overrides, each explained
# in the file itself.
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/cmake/debian/copyright DESTINATION share/doc/vkpose)
# A native package's changelog (one entry, this version) and the man page, gzipped as Debian wants.
string(TIMESTAMP vkpose_date "%a, %d %b %Y %H:%M:%S +0000" UTC)
file(WRITE ${CMAKE_BINARY_DIR}/debian/changelog "vkpose (${PROJECT_VERSION}) unstable; urgency=medium\n\n\
  * Built from the vkpose source tree with CPack.\n\n -- ${VKPOSE_PACKAGE_MAINTAINER}  ${vkpose_date}\n")
foreach(f changelog:${CMAKE_BINARY_DIR}/debian/changelog vkpose.1:${CMAKE_CURRENT_SOURCE_DIR}/cmake/debian/vkpose.1)
  string(REGEX REPLACE ":.*" "" name "${f}")
  string(REGEX REPLACE "^[^:]*:" "" path "${f}")
  execute_process(COMMAND gzip -9nc ${path} OUTPUT_FILE ${CMAKE_BINARY_DIR}/debian/${name}.gz)
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/debian/changelog.gz DESTINATION share/doc/vkpose)
install(FILES ${CMAKE_BINARY_DIR}/debian/vkpose.1.gz DESTINATION share/man/man1)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/cmake/debian/vkpose.lintian-overrides
        DESTINATION share/lintian/overrides RENAME vkpose)
include(CPack)

# The arm64 cross build's tests, run under qemu from this (native) build's CTest.
option(VKPOSE_ARM64_TESTS "cross-build for arm64 (tools/build_arm64.sh), test it under qemu, package both" OFF)
if(VKPOSE_ARM64_TESTS AND VKPOSE_BUILD_TESTS AND NOT CMAKE_CROSSCOMPILING)
  include(${CMAKE_CURRENT_LIST_DIR}/arm64_tests.cmake)
endif()

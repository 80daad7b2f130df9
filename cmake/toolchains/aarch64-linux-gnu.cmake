# Cross-compiling vkpose for arm64 Linux (Raspberry Pi 4/5, RK3588, Jetson Orin, Snapdragon boards)
# with Debian's cross compilers (crossbuild-essential-arm64) against an arm64 sysroot:
#   cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake \
#         -DVKPOSE_ARM64_SYSROOT=/path/to/sysroot -DVKPOSE_BUILD_PYTHON=OFF -DVKPOSE_BUILD_BENCHMARKS=OFF
# The sysroot holds the arm64 libraries and headers (Debian's layout, usr/lib/aarch64-linux-gnu):
# tools/build_arm64.sh makes one from Debian's arm64 packages (build-arm64/sysroot); a board's
# root file system (or a copy of it) works too. Without VKPOSE_ARM64_SYSROOT (or CMAKE_SYSROOT)
# the cross compiler's own /usr/aarch64-linux-gnu is used, which has libc but no Vulkan/OpenCV.
# Programs run at build time (glslangValidator, spirv-val, clang++ for the sanitizer tree) are the
# host's: SPIR-V does not depend on the architecture, so shaders are compiled once, on the host.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(VKPOSE_ARM64_TRIPLE aarch64-linux-gnu CACHE STRING "GNU triple of the cross compilers")
set(CMAKE_C_COMPILER ${VKPOSE_ARM64_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${VKPOSE_ARM64_TRIPLE}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${VKPOSE_ARM64_TRIPLE})

# The sysroot: VKPOSE_ARM64_SYSROOT (cache or environment), else CMAKE_SYSROOT if given.
if(NOT VKPOSE_ARM64_SYSROOT AND DEFINED ENV{VKPOSE_ARM64_SYSROOT})
  set(VKPOSE_ARM64_SYSROOT $ENV{VKPOSE_ARM64_SYSROOT})
endif()
if(VKPOSE_ARM64_SYSROOT)
  set(CMAKE_SYSROOT ${VKPOSE_ARM64_SYSROOT})
  # try_compile projects get the variable too (the toolchain file is read again there).
  set(ENV{VKPOSE_ARM64_SYSROOT} ${VKPOSE_ARM64_SYSROOT})
endif()
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES VKPOSE_ARM64_SYSROOT VKPOSE_ARM64_TRIPLE)

# Libraries, headers and CMake packages only from the sysroot; programs only from the host.
set(CMAKE_FIND_ROOT_PATH ${CMAKE_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# pkg-config (if a package uses it) reads the sysroot's .pc files.
if(CMAKE_SYSROOT)
  set(ENV{PKG_CONFIG_SYSROOT_DIR} ${CMAKE_SYSROOT})
  set(ENV{PKG_CONFIG_LIBDIR} ${CMAKE_SYSROOT}/usr/lib/${VKPOSE_ARM64_TRIPLE}/pkgconfig:${CMAKE_SYSROOT}/usr/share/pkgconfig)
endif()

# Built arm64 programs run under user-mode qemu where CMake needs to run one (gtest's test
# discovery, try_run), with the sysroot's dynamic loader and libraries.
find_program(VKPOSE_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64 NO_CMAKE_FIND_ROOT_PATH)
if(VKPOSE_QEMU_AARCH64)
  if(CMAKE_SYSROOT)
    set(CMAKE_CROSSCOMPILING_EMULATOR ${VKPOSE_QEMU_AARCH64} -L ${CMAKE_SYSROOT})
  else()
    set(CMAKE_CROSSCOMPILING_EMULATOR ${VKPOSE_QEMU_AARCH64} -L /usr/${VKPOSE_ARM64_TRIPLE})
  endif()
endif()
# gtest_discover_tests lists the tests when ctest runs, not after every link under qemu.
set(CMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE PRE_TEST)

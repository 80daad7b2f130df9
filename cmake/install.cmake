# cmake --install build --prefix P: the library (with the internal static libraries it links),
# the public headers, the vkpose CLI, the Python module and the CMake package, so that
#   find_package(vkpose) -> target vkpose::vkpose   (dependencies found by vkposeConfig.cmake)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(VKPOSE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vkpose)

install(TARGETS vkpose_library vkpose_pipeline vkpose_models vkpose_engine vkpose_base EXPORT vkposeTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS vkpose RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/api/include/vkpose ${CMAKE_BINARY_DIR}/generated/include/vkpose
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES core/error.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vkpose)  # <vkpose/error.h>
install(EXPORT vkposeTargets NAMESPACE vkpose:: DESTINATION ${VKPOSE_CMAKE_DIR})
configure_package_config_file(cmake/vkposeConfig.cmake.in ${CMAKE_BINARY_DIR}/vkposeConfig.cmake
                              INSTALL_DESTINATION ${VKPOSE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/vkposeConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/vkposeConfig.cmake ${CMAKE_BINARY_DIR}/vkposeConfigVersion.cmake
        DESTINATION ${VKPOSE_CMAKE_DIR})
if(VKPOSE_BUILD_PYTHON)
  # Debian's layout: P/lib/python3/dist-packages (PYTHONPATH=P/lib/python3/dist-packages).
  install(TARGETS vkpose_python LIBRARY DESTINATION lib/python3/dist-packages)
endif()

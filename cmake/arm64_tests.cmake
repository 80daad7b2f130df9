# -DVKPOSE_ARM64_TESTS=ON (cmake/packaging.cmake includes this in the native build): the arm64
# cross build, its tests under qemu-aarch64-static with the sysroot's lavapipe, and both Debian
# packages, as CTest tests of the native build (ctest --test-dir build). About 15 minutes on
# 2 cores, most of it the cross build; each test's time is in its output.
set(VKPOSE_ARM64_DIR ${CMAKE_CURRENT_SOURCE_DIR}/build-arm64 CACHE PATH "the arm64 cross build (tools/build_arm64.sh)")
set(arm64_run bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/arm64/run_under_qemu.sh ${VKPOSE_ARM64_DIR} ${CMAKE_CURRENT_SOURCE_DIR})

# The sysroot (cached .deb files: no download after the first run) and the cross build.
add_test(NAME arm64.build COMMAND ${CMAKE_COMMAND} -E env VKPOSE_ARM64_DIR=${VKPOSE_ARM64_DIR}
         bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/build_arm64.sh)
set_tests_properties(arm64.build PROPERTIES FIXTURES_SETUP arm64_build TIMEOUT 1800)

# Under qemu (each a few seconds to a minute; the times are measured in docs/BOARDS.md):
add_test(NAME arm64.info COMMAND ${arm64_run} info)
# CPU-only checks: portability (char signedness, alignment, widths), the weights file, JSON, numbers.
add_test(NAME arm64.gtest.cpu COMMAND ${arm64_run} gtest
         "Portability.*:StrictNumbers.*:OptionParser.*:Json.*:Sha256.*:HalfConversion.*:ContainerRules.*:DeviceProfiles.TableHas*:DeviceProfiles.Unknown*:DeviceProfiles.Clamps*")
# Engine and op kernels on lavapipe, small shapes, under the validation layer.
add_test(NAME arm64.gtest.ops COMMAND ${arm64_run} gtest
         "VkTest.AddMatchesReference:VkTest.ActivationsMatchReference:VkTest.LayerNormMatchesReference:VkTest.SoftmaxMatchesReference:VkTest.SoftmaxPoolMatchesReference:VkTest.ExclusiveScanMatchesStd:VkTest.GatherRowsKeepsTheIndexShape:VkTest.GatherMaxMatchesReference:VkTest.KnnMatchesReferenceOnRandomPoints:VkTest.GemmAnyTileMatchesReference:VkTest.RecordedOnceReplayedWithNewInputs:VkTest.BarriersOnlyWhereDataFlows:VkTest.InputAndOutputSizesAreChecked:VkTest.ValidationLayerReportsMisuse:Shapes/MatMulTest.*")
# The committed tiny golden set (no Python): preprocessing, RandLA-Net and the heads against it.
add_test(NAME arm64.gtest.golden_tiny COMMAND ${arm64_run} gtest "Golden/*.*/tiny")
# One device profile (engine/device_profiles.cpp) with op tests: its limits and work budget.
add_test(NAME arm64.profile.rpi5 COMMAND ${arm64_run} profile rpi5
         "VkTest.ProfileContextSeesTheProfilesLimits:VkTest.RecorderRejectsWhatTheProfilesDeviceWould:VkTest.AddMatchesReference:VkTest.SoftmaxPoolMatchesReference:VkTest.GemmAnyTileMatchesReference:VkTest.KnnMatchesReferenceOnRandomPoints")
# Hostile input that exercises the parsers: one-line errors from the arm64 vkpose, no crash.
foreach(case config_meanshift_bw_inf config_depths_huge config_dataset_unknown object_diameter_zero
             container_misaligned verify_no_checksum model_fifo camera_hex camera_trailing_comma camera_json_hex
             camera_name_too_long depth_scale_trailing seed_2_32 seed_fraction repeated_option results_hex
             results_trailing_comma depth_dicom)
  add_test(NAME arm64.hostile.${case} COMMAND ${arm64_run} hostile ${case})
endforeach()
# The bundled example (whatever examples/ape holds): arm64 and native poses within 1 mm / 0.5 deg.
add_test(NAME arm64.example COMMAND ${arm64_run} example $<TARGET_FILE:vkpose> ${CMAKE_CURRENT_SOURCE_DIR}/examples/ape)
set_tests_properties(arm64.example PROPERTIES TIMEOUT 900)

get_property(vkpose_all_tests DIRECTORY PROPERTY TESTS)
foreach(t ${vkpose_all_tests})
  if(t MATCHES "^arm64\\." AND NOT t STREQUAL "arm64.build")
    set_property(TEST ${t} APPEND PROPERTY FIXTURES_REQUIRED arm64_build)
  endif()
endforeach()

# The Debian packages: cpack here (amd64) and in the cross build (arm64), their fields and
# contents, lintian, and the amd64 package's vkpose run on the example from a scratch root.
add_test(NAME package.deb.amd64 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/arm64/check_packages.sh amd64
         ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR} $<TARGET_FILE:vkpose>)
add_test(NAME package.deb.arm64 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/arm64/check_packages.sh arm64
         ${VKPOSE_ARM64_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(package.deb.amd64 package.deb.arm64 PROPERTIES TIMEOUT 600)
set_tests_properties(package.deb.arm64 PROPERTIES FIXTURES_REQUIRED arm64_build)

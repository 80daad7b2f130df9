# The second lavapipe: Mesa 25.0.7 from Debian 12's bookworm-backports, unpacked into the build
# by tools/fetch_lavapipe.sh (tools/setup.sh runs it; the system's driver stays as it is). The
# tests below run on it, named mesa25.<test>, each under the validation layer like the rest:
#   - mesa25.info: `vkpose info` reports the driver it runs on (Mesa 25.0.7);
#   - mesa25.gtest.golden_tiny: the committed tiny golden set (preprocessing, RandLA-Net, heads);
#   - mesa25.gtest.gemm: the GEMM, convolution and Winograd op tests (shapes, read paths, the
#     tiles the rules choose, fp16 storage), without GemmAnyTileMatchesReference and
#     GemmEveryTuningCandidateMatchesReference: their pipelines of forced tiles (24, and the
#     tuner's candidates on both read paths) take over 10 minutes to compile there with Mesa's
#     shader cache cold, against 15 s on Mesa 22.3.6, which runs them in the main suite;
#   - KernelPreferences.*: the record lavapipe gets there;
#   - mesa25.example: the bundled example's pose (tests/cli/estimate_example.sh);
#   - mesa25.profile.mali-g610.example: one device profile, the one on storage-buffer reads.
# 27 s with Mesa's shader cache warm (loaded 2-core VM). Without the folder (no
# tools/fetch_lavapipe.sh run) they are not registered, and configuring says so.
set(VKPOSE_MESA25_DIR ${CMAKE_BINARY_DIR}/mesa-25.0.7 CACHE PATH "Mesa 25.0.7's lavapipe (tools/fetch_lavapipe.sh)")
if(NOT EXISTS ${VKPOSE_MESA25_DIR}/complete)
  message(STATUS "No Mesa 25.0.7 lavapipe in ${VKPOSE_MESA25_DIR}: the mesa25.* tests are not registered "
                 "(run tools/fetch_lavapipe.sh ${CMAKE_BINARY_DIR})")
  return()
endif()
execute_process(COMMAND dpkg-architecture -qDEB_HOST_MULTIARCH OUTPUT_VARIABLE mesa25_multiarch
                OUTPUT_STRIP_TRAILING_WHITESPACE)
set(mesa25_env "VK_ICD_FILENAMES=${VKPOSE_MESA25_DIR}/lvp_icd.json"
               "LD_LIBRARY_PATH=${VKPOSE_MESA25_DIR}/root/usr/lib/${mesa25_multiarch}")

add_test(NAME mesa25.info COMMAND vkpose info)
set_tests_properties(mesa25.info PROPERTIES PASS_REGULAR_EXPRESSION "Mesa 25\\.0\\.7")
# vkpose_tests' main turns the validation layer on.
add_test(NAME mesa25.gtest.golden_tiny COMMAND vkpose_tests --gtest_filter=Golden/*.*/tiny)
add_test(NAME mesa25.gtest.gemm COMMAND vkpose_tests
         "--gtest_filter=*MatMulTest.*:*Conv2dTest.*:*WinogradTest.*:VkTest.Gemm*:VkTest.MatMul*:VkTest.Conv2d*:VkTest.Winograd*:Fp16Storage.GemmAndConvolutions:KernelPreferences.*:-VkTest.GemmAnyTileMatchesReference:VkTest.GemmEveryTuningCandidateMatchesReference")
add_test(NAME mesa25.example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/estimate_example.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${VKPOSE_MESA25_DIR})
add_test(NAME mesa25.profile.mali-g610.example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/device_profiles.sh
         $<TARGET_FILE:vkpose> example ${VKPOSE_EXAMPLE} mali-g610)
set_tests_properties(mesa25.profile.mali-g610.example PROPERTIES ENVIRONMENT "VKPOSE_DEVICE_PROFILE=mali-g610")
foreach(t mesa25.info mesa25.gtest.golden_tiny mesa25.gtest.gemm mesa25.example mesa25.profile.mali-g610.example)
  set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT ${mesa25_env} "VKPOSE_VALIDATION=1")
endforeach()

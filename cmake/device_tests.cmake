# lavapipe at both vector widths, and the device bundle. Included from the top-level
# CMakeLists.txt before the cli.* tests are put under the validation layer.
#
# vkpose runs lavapipe at 512 bits on AVX-512 hosts (engine/vector_width.h) and Mesa's 256
# elsewhere; the tiny golden set's parity and the bundled example run at both widths on every
# host (512 bits works, slower, on AVX2 hosts, and gives subgroups of 16). VKPOSE_DEVICE picks
# lavapipe where a GPU is present too.
foreach(width 256 512)
  set(env "LP_NATIVE_VECTOR_WIDTH=${width};VKPOSE_DEVICE=llvmpipe")
  set(out ${CMAKE_BINARY_DIR}/vector_width_${width})
  file(MAKE_DIRECTORY ${out})
  add_test(NAME cli.vector_width.${width}.verify_tiny COMMAND ${VKPOSE_PYTHON} weights_converter/verification/verify.py
           --golden tests/data/tiny --vkpose $<TARGET_FILE:vkpose> WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME cli.vector_width.${width}.estimate_example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/estimate_example.sh
           $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${out})
  add_test(NAME cli.vector_width.${width}.example_accuracy COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/example_accuracy.sh
           $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data)
  set_tests_properties(cli.vector_width.${width}.verify_tiny cli.vector_width.${width}.estimate_example
                       cli.vector_width.${width}.example_accuracy PROPERTIES ENVIRONMENT "${env}")
endforeach()
# The width vkpose chooses, what it reports, and the user's LP_NATIVE_VECTOR_WIDTH winning.
add_test(NAME cli.vector_width.choice COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/vector_width.sh $<TARGET_FILE:vkpose>)
set_tests_properties(cli.vector_width.choice PROPERTIES ENVIRONMENT "VKPOSE_DEVICE=llvmpipe")

# tools/device_bundle.sh --fast, and the bundle's device_check.sh --quick in a clean environment
# (env -i, only the bundle's libraries) on this machine's lavapipe; and its failure without a
# Vulkan driver.
add_test(NAME cli.device_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/device_bundle.sh
         ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(cli.device_bundle PROPERTIES TIMEOUT 300)

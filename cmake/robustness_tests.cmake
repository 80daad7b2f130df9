# What a robot's days of running need (included from CMakeLists.txt inside VKPOSE_BUILD_TESTS):
# a short soak that fails on memory growth, driver faults injected on cue through the command
# line, and four processes started together on one empty cache. The C++ sides (faults through the
# API, four estimators in four threads, Vulkan objects left alive) are in vkpose_tests; the
# Python module's (four threads, a collected estimator's device released) in tests/python.

# 300 frames of the bundled example through the streaming API; RSS and device memory may not
# grow by more than 1 MiB after the first 100, nor the threads in number (the long soak is
# `vkpose bench --soak 100000`). The script checks the exit code and the growth line.
add_test(NAME cli.soak COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/soak.sh $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE}
         300 100 1)
set_tests_properties(cli.soak PROPERTIES TIMEOUT 600)

foreach(case lost_device_overlay timeout_overlay out_of_memory lost_device_stream lost_device_eval bad_value)
  add_test(NAME cli.faults.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/faults.sh
           $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/data/lmo ${case})
  set_tests_properties(cli.faults.${case} PROPERTIES TIMEOUT 300)
endforeach()

add_test(NAME cli.concurrent_starts COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/concurrent_starts.sh
         $<TARGET_FILE:vkpose> ${VKPOSE_EXAMPLE})
set_tests_properties(cli.concurrent_starts PROPERTIES TIMEOUT 600)

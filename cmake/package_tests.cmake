# Tests of what a user gets: the installed package (examples/consumer, the README's snippets), the
# Python module, and the one-way layering of the sources and libraries. Included inside
# VKPOSE_BUILD_TESTS.
set(VKPOSE_PACKAGE_TEST_DIR ${CMAKE_BINARY_DIR}/package_test)
# cmake --install into a fresh prefix (a few seconds); the tests below build against it.
add_test(NAME package.install COMMAND bash -c "rm -rf '${VKPOSE_PACKAGE_TEST_DIR}/prefix' && \
  ${CMAKE_COMMAND} --install '${CMAKE_BINARY_DIR}' --prefix '${VKPOSE_PACKAGE_TEST_DIR}/prefix' > /dev/null && \
  ! grep -rl '${CMAKE_BINARY_DIR}\\|${CMAKE_CURRENT_SOURCE_DIR}' '${VKPOSE_PACKAGE_TEST_DIR}/prefix/lib/cmake'")
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP vkpose_package)
# examples/consumer configured with find_package(vkpose) from the prefix, built, run on the
# bundled example; its JSON must equal the installed CLI's (about 40 s).
add_test(NAME package.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/package/consumer.sh
         ${VKPOSE_PACKAGE_TEST_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
# The README's "use from C++" and "use from Python" snippets, extracted and run (about 40 s).
add_test(NAME package.readme_snippets COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/package/readme_snippets.sh
         ${VKPOSE_PACKAGE_TEST_DIR} ${CMAKE_CURRENT_SOURCE_DIR} ${VKPOSE_PYTHON})
set_tests_properties(package.consumer package.readme_snippets PROPERTIES FIXTURES_REQUIRED vkpose_package TIMEOUT 300)
# The Python module from the build tree, with Debian's pytest (about 20 s).
add_test(NAME python.vkpose_module COMMAND ${VKPOSE_PYTHON} -m pytest -q -p no:cacheprovider
         ${CMAKE_CURRENT_SOURCE_DIR}/tests/python/test_vkpose_module.py WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.vkpose_module PROPERTIES TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VKPOSE_CLI=$<TARGET_FILE:vkpose>;VKPOSE_VALIDATION=1")
add_test(NAME python.camera_mapping COMMAND ${VKPOSE_PYTHON} -m pytest -q -p no:cacheprovider
         ${CMAKE_CURRENT_SOURCE_DIR}/tests/python/test_camera_mapping.py WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.camera_mapping PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED golden_tiny_rgb
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VKPOSE_VALIDATION=1;VKPOSE_GOLDEN_RGB_DIR=${CMAKE_BINARY_DIR}/golden/tiny_rgb")
# core <- engine <- models <- pipeline <- library <- CLI: no include, target link or symbol points
# up (a second). It reads the link graph from CMake's file API, asked for here.
file(WRITE ${CMAKE_BINARY_DIR}/.cmake/api/v1/query/codemodel-v2 "")
add_test(NAME repo.layering COMMAND ${VKPOSE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/package/layering.py
         ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
# The library alone configures with GoogleTest and Google Benchmark made unfindable (about 10 s).
add_test(NAME package.configure_library_only COMMAND bash -c "rm -rf '${VKPOSE_PACKAGE_TEST_DIR}/library_only' && \
  ${CMAKE_COMMAND} -S '${CMAKE_CURRENT_SOURCE_DIR}' -B '${VKPOSE_PACKAGE_TEST_DIR}/library_only' -G Ninja \
  -DVKPOSE_BUILD_TESTS=OFF -DVKPOSE_BUILD_BENCHMARKS=OFF -DVKPOSE_BUILD_TOOLS=OFF -DVKPOSE_BUILD_PYTHON=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON > '${VKPOSE_PACKAGE_TEST_DIR}/library_only.log'")

# Compiles every shaders/**/*.comp to SPIR-V with glslangValidator, validates it with spirv-val
# and embeds all modules into one generated C++ file (VKPOSE_SHADER_CPP). A shader that does not
# compile or validate fails the build; nothing is compiled or read from disk at run time.
file(GLOB_RECURSE VKPOSE_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.comp)
file(GLOB_RECURSE VKPOSE_SHADER_INCLUDES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl)
set(spv_dir ${CMAKE_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${spv_dir})
set(spv_files)
foreach(shader ${VKPOSE_SHADERS})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR}/shaders ${shader})
  string(REGEX REPLACE "\\.comp$" "" name ${rel})
  string(REPLACE "/" "_" name ${name})
  set(spv ${spv_dir}/${name}.spv)
  add_custom_command(
    OUTPUT ${spv}
    COMMAND ${GLSLANG_VALIDATOR} --quiet -V --target-env vulkan1.1 -I${CMAKE_CURRENT_SOURCE_DIR}/shaders
            -o ${spv} ${shader}
    COMMAND ${SPIRV_VAL} --target-env vulkan1.1 ${spv}
    DEPENDS ${shader} ${VKPOSE_SHADER_INCLUDES}
    COMMENT "GLSL -> SPIR-V ${rel}"
    VERBATIM)
  list(APPEND spv_files ${spv})
endforeach()
set(VKPOSE_SHADER_CPP ${CMAKE_BINARY_DIR}/generated/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${VKPOSE_SHADER_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${VKPOSE_SHADER_CPP} "-DSPV_FILES=${spv_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_spirv.cmake
  DEPENDS ${spv_files} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_spirv.cmake
  COMMENT "Embedding SPIR-V modules"
  VERBATIM)

# Compiles every shaders/**/*.comp to SPIR-V with glslangValidator, validates it with spirv-val
# and embeds all modules into one generated C++ file (VKPOSE_SHADER_CPP), with the SPIR-V
# capabilities each module declares. A shader that does not compile or validate fails the build;
# nothing is compiled or read from disk at run time.
#
# Variants: a shader lists the variants it supports on a line `// vkpose-variants: ssbo nosubgroup`;
# every combination is compiled from the one source with the variants' defines, as the module
# `<name>[.ssbo][.nosubgroup][.f16]` (in this order; engine/ops/read_path.h builds the same names).
#   ssbo        -DVKPOSE_READ_SSBO     read-only operands through storage buffers (shaders/read_path.glsl)
#   nosubgroup  -DVKPOSE_NO_SUBGROUPS  no subgroup operations (shaders/subgroup_vote.glsl)
#   f16         -DVKPOSE_F16           float operands may be stored as fp16 (shaders/read_path.glsl)
file(GLOB_RECURSE VKPOSE_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.comp)
file(GLOB_RECURSE VKPOSE_SHADER_INCLUDES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl)
set(VKPOSE_VARIANT_ssbo VKPOSE_READ_SSBO)
set(VKPOSE_VARIANT_nosubgroup VKPOSE_NO_SUBGROUPS)
set(VKPOSE_VARIANT_f16 VKPOSE_F16)
set(spv_dir ${CMAKE_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${spv_dir})
set(spv_files)
foreach(shader ${VKPOSE_SHADERS})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR}/shaders ${shader})
  string(REGEX REPLACE "\\.comp$" "" base ${rel})
  string(REPLACE "/" "_" base ${base})
  file(STRINGS ${shader} marker REGEX "^// vkpose-variants:")
  string(REGEX REPLACE "^// vkpose-variants:" "" marker "${marker}")
  separate_arguments(listed UNIX_COMMAND "${marker}")
  foreach(v ${listed})
    if(NOT DEFINED VKPOSE_VARIANT_${v})
      message(FATAL_ERROR "shaders/${rel}: unknown variant '${v}' (known: ssbo nosubgroup f16)")
    endif()
  endforeach()
  # Every combination of the listed variants, in the fixed order above.
  set(names ${base})
  set(defines_${base})
  foreach(v ssbo nosubgroup f16)
    if(v IN_LIST listed)
      set(added)
      foreach(n ${names})
        set(defines_${n}.${v} ${defines_${n}} -D${VKPOSE_VARIANT_${v}})
        list(APPEND added ${n}.${v})
      endforeach()
      list(APPEND names ${added})
    endif()
  endforeach()
  foreach(name ${names})
    set(spv ${spv_dir}/${name}.spv)
    add_custom_command(
      OUTPUT ${spv}
      COMMAND ${GLSLANG_VALIDATOR} --quiet -V --target-env vulkan1.1 ${defines_${name}}
              -I${CMAKE_CURRENT_SOURCE_DIR}/shaders -o ${spv} ${shader}
      COMMAND ${SPIRV_VAL} --target-env vulkan1.1 ${spv}
      DEPENDS ${shader} ${VKPOSE_SHADER_INCLUDES}
      COMMENT "GLSL -> SPIR-V ${name}"
      VERBATIM)
    list(APPEND spv_files ${spv})
  endforeach()
endforeach()
set(VKPOSE_SHADER_CPP ${CMAKE_BINARY_DIR}/generated/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${VKPOSE_SHADER_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${VKPOSE_SHADER_CPP} "-DSPV_FILES=${spv_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_spirv.cmake
  DEPENDS ${spv_files} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_spirv.cmake
  COMMENT "Embedding SPIR-V modules"
  VERBATIM)

// Float operands, declared once for every read path and storage precision of a kernel:
//  - default: read-only operands through uniform texel buffers, the fastest read on lavapipe;
//    the view's format decides what an index counts (RGBA32F/RGBA32UI: vec4s, R32F/R32I: scalars)
//    and how a value is stored (an R16F/RGBA16F view converts fp16 on fetch);
//  - VKPOSE_READ_SSBO (the `ssbo` variant, for devices whose maxTexelBufferElements is too small
//    for the tensor, or without the texel formats): storage buffers, one binding seen both as
//    4-vectors and as scalars (aliased blocks; only the one a kernel uses is statically used);
//  - VKPOSE_F16 (the `f16` variant: fp16 storage, fp32 arithmetic): every storage block is also
//    declared with 16-bit elements, and bit b of the specialization constant F16_BINDINGS
//    (id 31, engine/pipeline.h) says that binding b holds fp16 values. Loads widen to fp32 and
//    stores round to nearest (OpFConvert), so registers and accumulators stay fp32.
// READ_F32(b, name) / READ_I32 / READ_U32 declare read-only operand b; load4(name, i) reads
// 4-vector i, load1(name, i) scalar i. BUFFER_F32(b, name) declares a read-only operand that is
// always a storage buffer (bload4/bload1), WRITE_F32(b, name) a write-only one (store4/store1).
// The op binds the descriptor type, view format and F16_BINDINGS to match (engine/ops/read_path.h).
#ifdef VKPOSE_F16
#extension GL_EXT_shader_16bit_storage : require
layout(constant_id = 31) const int F16_BINDINGS = 0;
#define STORAGE_F32_(b, name, access) \
  layout(binding = b) access buffer name##_vectors { vec4 name##_4[]; }; \
  layout(binding = b) access buffer name##_scalars { float name##_1[]; }; \
  layout(binding = b) access buffer name##_half_vectors { f16vec4 name##_4h[]; }; \
  layout(binding = b) access buffer name##_half_scalars { float16_t name##_1h[]; }; \
  const bool name##_is_half = (F16_BINDINGS & (1 << b)) != 0
#define bload4(name, i) (name##_is_half ? vec4(name##_4h[i]) : name##_4[i])
#define bload1(name, i) (name##_is_half ? float(name##_1h[i]) : name##_1[i])
#define store4(name, i, v) do { if (name##_is_half) name##_4h[i] = f16vec4(v); else name##_4[i] = (v); } while (false)
#define store1(name, i, v) do { if (name##_is_half) name##_1h[i] = float16_t(v); else name##_1[i] = (v); } while (false)
#else
#define STORAGE_F32_(b, name, access) \
  layout(binding = b) access buffer name##_vectors { vec4 name##_4[]; }; \
  layout(binding = b) access buffer name##_scalars { float name##_1[]; }
#define bload4(name, i) name##_4[i]
#define bload1(name, i) name##_1[i]
#define store4(name, i, v) name##_4[i] = (v)
#define store1(name, i, v) name##_1[i] = (v)
#endif
#define BUFFER_F32(b, name) STORAGE_F32_(b, name, readonly)
#define WRITE_F32(b, name) STORAGE_F32_(b, name, writeonly)

#ifdef VKPOSE_READ_SSBO
#define READ_BUFFER_(b, name, scalar, vector) \
  layout(binding = b) readonly buffer name##_vectors { vector name##_4[]; }; \
  layout(binding = b) readonly buffer name##_scalars { scalar name##_1[]; }
#define READ_F32(b, name) BUFFER_F32(b, name)
#define READ_I32(b, name) READ_BUFFER_(b, name, int, ivec4)
#define READ_U32(b, name) READ_BUFFER_(b, name, uint, uvec4)
#define load4(name, i) bload4(name, i)
#define load1(name, i) bload1(name, i)
#define iload4(name, i) name##_4[i]
#define iload1(name, i) name##_1[i]
#else
// Image types without a sampler (GL_EXT_samplerless_texture_functions): a sampled image of a
// buffer is deprecated SPIR-V, which Mesa 25 reports as a warning on every module.
#extension GL_EXT_samplerless_texture_functions : require
#define READ_F32(b, name) layout(binding = b) uniform textureBuffer name
#define READ_I32(b, name) layout(binding = b) uniform itextureBuffer name
#define READ_U32(b, name) layout(binding = b) uniform utextureBuffer name
#define load4(name, i) texelFetch(name, i)
#define load1(name, i) texelFetch(name, i).r
#define iload4(name, i) texelFetch(name, i)
#define iload1(name, i) texelFetch(name, i).r
#endif

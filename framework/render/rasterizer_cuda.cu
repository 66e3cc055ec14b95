// CUDA back end: one thread per Gaussian for projection and the parameter backward
// (gaussian_impl.h), a CUB radix sort of (tile << 32 | depth bits) keys for the tile lists, and one
// 16x16 block per tile for blending, each thread a pixel walking the tile's list in batches staged
// in shared memory (geometry and channel values). The backward sums each Gaussian's row of
// gradient sums over a warp with one transposed reduction, over the block in shared memory, and
// adds it to global memory once per tile.
#include "framework/render/rasterizer_cuda.h"

#include <cuda_runtime.h>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cstdint>

#include "framework/core/check.h"
#include "framework/render/class_slots_impl.h"
#include "framework/render/cuda_helpers.cuh"
#include "framework/render/gaussian_impl.h"
#include "framework/render/rasterizer_cpu.h"
#include "framework/render/stage_clock.h"
#include "framework/render/workspace.h"

namespace ccgs::render {

namespace {

using cuda::Blocks;
using cuda::kThreads;  // threads per block of per-Gaussian kernels
using cuda::ThreadIndex;

constexpr int kBlock = kTileSize * kTileSize;  // threads per tile block

int TileBits(int tile_count) {
  int bits = 0;
  while ((1LL << bits) < tile_count) ++bits;
  return bits;
}

// Host pointers handed to the CUDA back end would crash a kernel; say which one instead.
void CheckDevicePointer(const void* pointer, const char* name) {
  if (!pointer) return;
  cudaPointerAttributes attributes{};
  const cudaError_t error = cudaPointerGetAttributes(&attributes, pointer);
  if (error != cudaSuccess) cudaGetLastError();
  CCGS_CHECK_INPUT(error == cudaSuccess && (attributes.type == cudaMemoryTypeDevice ||
                                            attributes.type == cudaMemoryTypeManaged),
                   "render (CUDA back end): " << name << " is not CUDA device memory");
}

RenderWorkspace& WorkspaceOf(const ForwardState& state) {
  CCGS_CHECK(state.workspace, "render: CUDA state has no workspace (was Forward run on CUDA?)");
  return *state.workspace;
}

__global__ void ProjectKernel(std::int64_t n, CameraView<float> cam, GaussianParams g, float low_pass, int tiles_x,
                              int tiles_y, ProjectionBuffers<float> out) {
  const std::int64_t i = ThreadIndex();
  if (i < n) ProjectOne(i, cam, g, low_pass, tiles_x, tiles_y, out);
}

// One (tile, depth) key per tile each drawn Gaussian overlaps, in Gaussian order.
__global__ void DuplicateKernel(std::int64_t n, const float* means2d, const std::int32_t* radii, const float* depths,
                                const std::int32_t* offsets, int tiles_x, int tiles_y, std::uint64_t* keys,
                                std::int32_t* ids) {
  const std::int64_t i = ThreadIndex();
  if (i >= n || radii[i] == 0) return;
  std::int64_t at = i == 0 ? 0 : offsets[i - 1];
  int x0, y0, x1, y1;
  TileRect(Vec2<float>{means2d[2 * i], means2d[2 * i + 1]}, radii[i], tiles_x, tiles_y, kTileSize, &x0, &y0, &x1,
           &y1);
  const std::uint64_t depth_bits = __float_as_uint(depths[i]);  // depth > 0: bits sort as values
  for (int ty = y0; ty < y1; ++ty)
    for (int tx = x0; tx < x1; ++tx) {
      keys[at] = (static_cast<std::uint64_t>(ty * tiles_x + tx) << 32) | depth_bits;
      ids[at] = static_cast<std::int32_t>(i);
      ++at;
    }
}

__global__ void TileRangesKernel(std::int64_t m, const std::uint64_t* keys, std::int32_t* ranges) {
  const std::int64_t i = ThreadIndex();
  if (i >= m) return;
  const std::int32_t tile = static_cast<std::int32_t>(keys[i] >> 32);
  if (i == 0) {
    ranges[2 * tile] = 0;
  } else {
    const std::int32_t previous = static_cast<std::int32_t>(keys[i - 1] >> 32);
    if (previous != tile) {
      ranges[2 * previous + 1] = static_cast<std::int32_t>(i);
      ranges[2 * tile] = static_cast<std::int32_t>(i);
    }
  }
  if (i == m - 1) ranges[2 * tile + 1] = static_cast<std::int32_t>(m);
}

struct BlendInputs {
  int width, height, tiles_x;
  const std::int32_t* ranges;
  const std::int32_t* ids;
  const float* means2d;
  const float* conics;
  const float* opacities;
  const float* colors;
  const float* depths;
  const float* features;
  int feature_dim;
  float bg[3];
};

// The value of channel c of Gaussian g (colour, depth, features).
__device__ __forceinline__ float ChannelValue(const BlendInputs& in, std::int32_t g, int c, int d_count) {
  if (c < 3) return in.colors[3 * g + c];
  if (c == kDepthChannel) return in.depths[g];
  return in.features[static_cast<std::int64_t>(g) * d_count + (c - kFeatureOffset)];
}

// One batch of a tile's list staged in shared memory by the threads that load its Gaussians: id,
// projected mean, conic and opacity, and, with the feature count fixed at compile time (kD >= 0),
// the channel values, which every pixel then reads back as float4 broadcasts (otherwise they are
// read from global memory).
template <int kD, int kBatch>
struct TileBatch {
  static constexpr bool kStaged = kD >= 0;
  static constexpr int kArray = kStaged ? kFeatureOffset + kD : kMaxChannels;
  static_assert(!kStaged || kArray % 4 == 0, "staged rows are read as float4");
  struct Shared {
    std::int32_t id[kBatch];
    float2 mean[kBatch];
    float4 conic_opacity[kBatch];
    float cutoff[kBatch];  // SigmaCutoff of the opacity: beyond it the pixel skips without an exp
    float4 values[kStaged ? kBatch * kArray / 4 : 1];  // [kBatch, kArray / 4]
  };
  Shared* s;

  __device__ void Load(const BlendInputs& in, int slot, std::int32_t g) const {
    s->id[slot] = g;
    s->mean[slot] = make_float2(in.means2d[2 * g], in.means2d[2 * g + 1]);
    const float opacity = in.opacities[g];
    s->conic_opacity[slot] = make_float4(in.conics[3 * g], in.conics[3 * g + 1], in.conics[3 * g + 2], opacity);
    s->cutoff[slot] = SigmaCutoff(opacity);
    if constexpr (kStaged) {
      float* row = reinterpret_cast<float*>(s->values + slot * (kArray / 4));
      for (int c = 0; c < kArray; ++c) row[c] = ChannelValue(in, g, c, kD);
    }
  }
  __device__ __forceinline__ std::int32_t Id(int slot) const { return s->id[slot]; }
  __device__ __forceinline__ Vec2<float> Mean(int slot) const { return {s->mean[slot].x, s->mean[slot].y}; }
  __device__ __forceinline__ float4 ConicOpacity(int slot) const { return s->conic_opacity[slot]; }
  __device__ __forceinline__ float Cutoff(int slot) const { return s->cutoff[slot]; }
  // Channels [0, C) of entry `slot` into v.
  __device__ __forceinline__ void Values(const BlendInputs& in, int slot, int C, float (&v)[kArray]) const {
    if constexpr (kStaged) {
      const float4* row = s->values + slot * (kArray / 4);
      for (int q = 0; q < kArray / 4; ++q) {
        const float4 f = row[q];
        v[4 * q] = f.x;
        v[4 * q + 1] = f.y;
        v[4 * q + 2] = f.z;
        v[4 * q + 3] = f.w;
      }
    } else {
      for (int c = 0; c < C; ++c) v[c] = ChannelValue(in, s->id[slot], c, in.feature_dim);
    }
  }
};

// One pixel's walk of its tile's list [begin, end), front to back, in batches staged in shared
// memory by the block's threads: visit(slot, index, w) for every Gaussian that contributes, with
// `index` its place in the tile's list and w = alpha * T; stops where T would fall below
// kMinTransmittance. Every thread of the block calls it (the batches need them all); a pixel that
// takes no part starts with `done` set. Returns the pixel's final transmittance.
template <typename Batch, typename Visit>
__device__ __forceinline__ float WalkTileList(const BlendInputs& in, const Batch& entries, int begin, int end,
                                              float fx, float fy, bool done, Visit&& visit) {
  float trans = 1.0f;
  for (int base = begin; base < end; base += kBlock) {
    if (__syncthreads_count(done) == kBlock) break;  // also the barrier before reloading
    const int k = base + threadIdx.x;
    if (k < end) entries.Load(in, threadIdx.x, in.ids[k]);
    __syncthreads();
    const int batch = min(kBlock, end - base);
    for (int j = 0; !done && j < batch; ++j) {
      const float4 co = entries.ConicOpacity(j);
      const float sigma = GaussianSigma(entries.Mean(j), Sym2<float>{co.x, co.y, co.z}, fx, fy);
      float alpha, vis;
      if (sigma > entries.Cutoff(j) || !AlphaFromSigma(co.w, sigma, &alpha, &vis)) continue;
      const float next = trans * (1.0f - alpha);
      if (next < kMinTransmittance) {
        done = true;
        break;
      }
      visit(j, base - begin + j, alpha * trans);
      trans = next;
    }
  }
  return trans;
}

// kD >= 0 fixes the feature count at compile time (registers, staged values); -1 reads it at run
// time. The depth channel is blended only when a depth image is asked for.
template <int kD>
__global__ void __launch_bounds__(kBlock)
    BlendForwardKernel(BlendInputs in, RenderOutputs out, float* final_transmittance, std::int32_t* last_contributor) {
  using Batch = TileBatch<kD, kBlock>;
  constexpr int kArray = Batch::kArray;
  const int D = kD >= 0 ? kD : in.feature_dim;
  const int C = kFeatureOffset + D;
  const bool with_depth = out.depth != nullptr;
  const int tile = blockIdx.x;
  const int px = (tile % in.tiles_x) * kTileSize + threadIdx.x % kTileSize;
  const int py = (tile / in.tiles_x) * kTileSize + threadIdx.x / kTileSize;
  const bool inside = px < in.width && py < in.height;
  const int begin = in.ranges[2 * tile], end = in.ranges[2 * tile + 1];
  __shared__ typename Batch::Shared shared;
  const Batch entries{&shared};
  float acc[kArray];
  for (int c = 0; c < kArray; ++c) acc[c] = 0.0f;
  int last = 0;
  const float fx = static_cast<float>(px), fy = static_cast<float>(py);
  const float trans = WalkTileList(in, entries, begin, end, fx, fy, !inside, [&](int j, int index, float w) {
    float v[kArray];
    entries.Values(in, j, C, v);
    for (int c = 0; c < C; ++c)
      if (c != kDepthChannel || with_depth) acc[c] += w * v[c];
    last = index + 1;
  });
  if (!inside) return;
  const std::int64_t pix = static_cast<std::int64_t>(py) * in.width + px;
  final_transmittance[pix] = trans;
  last_contributor[pix] = last;
  if (out.color)
    for (int c = 0; c < 3; ++c) out.color[pix * 3 + c] = acc[c] + trans * in.bg[c];
  if (out.depth) out.depth[pix] = acc[kDepthChannel];
  if (out.alpha) out.alpha[pix] = 1.0f - trans;
  if (out.features)
    for (int d = 0; d < D; ++d) out.features[pix * D + d] = acc[kFeatureOffset + d];
}

// The slot operations of many threads adding to one Gaussian's row at once (class_slots_impl.h).
struct AtomicSlotOps {
  __device__ std::int32_t Load(const std::int32_t* p) const { return *reinterpret_cast<const volatile std::int32_t*>(p); }
  __device__ std::int32_t CompareExchange(std::int32_t* p, std::int32_t expected, std::int32_t desired) const {
    return atomicCAS(p, expected, desired);
  }
  __device__ void Add(float* p, float v) const { atomicAdd(p, v); }
};

// The vote's blend weights: each pixel walks its tile's list as BlendForwardKernel does (same skip
// and stop rules, geometry staged in shared memory) and adds alpha * T of every contributor to the
// contributor's slot for the pixel's class. Pixels of class -1 count for nothing.
__global__ void __launch_bounds__(kBlock)
    AddBlendWeightsKernel(BlendInputs in, const std::int32_t* pixel_class, ClassSlots slots) {
  using Batch = TileBatch<-1, kBlock>;
  const int tile = blockIdx.x;
  const int px = (tile % in.tiles_x) * kTileSize + threadIdx.x % kTileSize;
  const int py = (tile / in.tiles_x) * kTileSize + threadIdx.x / kTileSize;
  const bool inside = px < in.width && py < in.height;
  const std::int32_t cls = inside ? pixel_class[static_cast<std::int64_t>(py) * in.width + px] : -1;
  const int begin = in.ranges[2 * tile], end = in.ranges[2 * tile + 1];
  __shared__ typename Batch::Shared shared;
  const Batch entries{&shared};
  const float fx = static_cast<float>(px), fy = static_cast<float>(py);
  WalkTileList(in, entries, begin, end, fx, fy, cls < 0, [&](int j, int, float w) {
    const std::int64_t row = static_cast<std::int64_t>(entries.Id(j)) * slots.slots;
    AddToClassSlots(slots.label + row, slots.weight + row, slots.other + entries.Id(j), slots.slots, cls, w,
                    AtomicSlotOps{});
  });
}

// One step of TransposedWarpSum: lanes whose bit kHalf is set keep the upper half of the kHalf * 2
// live values and send the lower half to the partner lane (bit kHalf clear), which does the
// opposite; each adds what it receives.
template <int kHalf, int kSlots>
__device__ __forceinline__ void TransposeStep(float (&v)[kSlots], int lane) {
  if constexpr (kHalf >= 1) {
    const bool upper = (lane & kHalf) != 0;
#pragma unroll
    for (int i = 0; i < kHalf; ++i) {
      const float send = upper ? v[i] : v[i + kHalf];
      const float keep = upper ? v[i + kHalf] : v[i];
      v[i] = keep + __shfl_xor_sync(0xffffffffu, send, kHalf);
    }
    TransposeStep<kHalf / 2>(v, lane);
  }
}

// Sums kSlots values (a power of two up to 32) over the warp's 32 lanes with kSlots - 1 + log2(32 /
// kSlots) shuffles instead of 5 per value; afterwards lane L holds the warp's total of slot
// L % kSlots. Every lane must call it.
template <int kSlots>
__device__ __forceinline__ float TransposedWarpSum(float (&v)[kSlots], int lane) {
  static_assert(kSlots >= 1 && kSlots <= 32 && (kSlots & (kSlots - 1)) == 0, "a power of two up to 32");
  TransposeStep<kSlots / 2>(v, lane);
#pragma unroll
  for (int offset = kSlots; offset < 32; offset *= 2) v[0] += __shfl_xor_sync(0xffffffffu, v[0], offset);
  return v[0];
}

constexpr int PowerOfTwoAtLeast(int n) {
  int p = 1;
  while (p < n) p *= 2;
  return p;
}

constexpr int kBackwardBatch = kBlock / 2;  // list entries per batch (keeps the sums in shared memory)

// The blend backward, one block per tile, one thread per pixel walking its list back to front.
// For each Gaussian of a batch, each warp sums its pixels' contributions to the Gaussian's row of
// BlendGradientSums with one transposed warp reduction and adds the row into the batch's sums in
// shared memory (one lane per slot); after the batch, the block adds each touched row to global
// memory once, so a Gaussian costs one global atomic per slot per tile rather than per warp.
template <int kD>
__global__ void __launch_bounds__(kBlock)
    BlendBackwardKernel(BlendInputs in, const float* final_transmittance, const std::int32_t* last_contributor,
                        OutputGradients og, float* sum_rows) {
  using Batch = TileBatch<kD, kBackwardBatch>;
  constexpr int kArray = Batch::kArray;
  constexpr int kStride = BlendSumStride(kArray);  // a row of the batch's shared sums
  constexpr int kSlots = kStride >= 32 ? 32 : PowerOfTwoAtLeast(kStride);
  constexpr int kChunks = (kStride + 31) / 32;
  const int D = kD >= 0 ? kD : in.feature_dim;
  const int C = kFeatureOffset + D;
  const int S = BlendSumStride(C);  // a row of the global sums
  const int tile = blockIdx.x;
  const int px = (tile % in.tiles_x) * kTileSize + threadIdx.x % kTileSize;
  const int py = (tile / in.tiles_x) * kTileSize + threadIdx.x / kTileSize;
  const bool inside = px < in.width && py < in.height;
  const std::int64_t pix = inside ? static_cast<std::int64_t>(py) * in.width + px : 0;
  const int begin = in.ranges[2 * tile];
  const int last = inside ? last_contributor[pix] : 0;
  const float t_final = inside ? final_transmittance[pix] : 1.0f;
  float v_out[kArray];
  for (int c = 0; c < kArray; ++c) v_out[c] = 0.0f;
  float v_alpha_out = 0.0f;
  if (inside) {
    for (int c = 0; c < 3; ++c) v_out[c] = og.v_color ? og.v_color[pix * 3 + c] : 0.0f;
    v_out[kDepthChannel] = og.v_depth ? og.v_depth[pix] : 0.0f;
    for (int d = 0; d < D; ++d) v_out[kFeatureOffset + d] = og.v_features ? og.v_features[pix * D + d] : 0.0f;
    v_alpha_out = og.v_alpha ? og.v_alpha[pix] : 0.0f;
  }
  const float v_t_final = in.bg[0] * v_out[0] + in.bg[1] * v_out[1] + in.bg[2] * v_out[2] - v_alpha_out;

  __shared__ int s_max_last;
  __shared__ typename Batch::Shared shared;
  __shared__ float s_sums[kBackwardBatch * kStride];
  const Batch entries{&shared};
  if (threadIdx.x == 0) s_max_last = 0;
  for (int e = threadIdx.x; e < kBackwardBatch * kStride; e += kBlock) s_sums[e] = 0.0f;
  __syncthreads();
  atomicMax(&s_max_last, last);
  __syncthreads();
  const int stop = begin + s_max_last;  // nothing beyond any pixel's last contributor matters

  BlendBackwardWalk<float> walk{t_final, 0.0f, 0.0f, 0.0f};
  const float fx = static_cast<float>(px), fy = static_cast<float>(py);
  const int lane = threadIdx.x % 32;
  for (int top = stop; top > begin; top -= kBackwardBatch) {
    const int base = max(begin, top - kBackwardBatch);
    const int batch = top - base;
    __syncthreads();  // the previous batch's sums are flushed
    const int k = top - 1 - static_cast<int>(threadIdx.x);
    if (static_cast<int>(threadIdx.x) < batch) entries.Load(in, threadIdx.x, in.ids[k]);
    __syncthreads();
    for (int j = 0; j < batch; ++j) {
      const int list_index = top - 1 - j - begin;  // position in the tile's list
      const float4 co = entries.ConicOpacity(j);
      const Vec2<float> mean = entries.Mean(j);
      const Sym2<float> conic{co.x, co.y, co.z};
      float alpha = 0.0f, vis = 0.0f;
      const float sigma = GaussianSigma(mean, conic, fx, fy);
      const bool valid = inside && list_index < last && sigma <= entries.Cutoff(j) &&
                         AlphaFromSigma(co.w, sigma, &alpha, &vis);
      // Every lane takes part in the reduction below; lanes without a contribution add zeros.
      if (!__any_sync(0xffffffffu, valid)) continue;
      Vec2<float> v_mean2d{0.0f, 0.0f};
      Sym2<float> v_conic{0.0f, 0.0f, 0.0f};
      float v_opacity = 0.0f;
      float w = 0.0f;
      if (valid) {
        float v[kArray];
        entries.Values(in, j, C, v);
        float value_dot = 0.0f;
        for (int c = 0; c < C; ++c) value_dot += v[c] * v_out[c];
        const float v_alpha = BlendStepBackward(&walk, alpha, value_dot, t_final, v_t_final, &w);
        GaussianAlphaBackward(mean, conic, co.w, fx, fy, vis, v_alpha, &v_mean2d, &v_conic, &v_opacity);
      }
      const float geometry[kSumValues] = {v_mean2d.x, v_mean2d.y, v_conic.a, v_conic.b, v_conic.c, v_opacity};
#pragma unroll
      for (int chunk = 0; chunk < kChunks; ++chunk) {
        if (chunk * 32 >= S) break;
        float slot[kSlots];
#pragma unroll
        for (int i = 0; i < kSlots; ++i) {
          const int e = chunk * 32 + i;  // slot of the row: geometry, then channel e - kSumValues
          slot[i] = e < kSumValues ? geometry[e] : (e - kSumValues < kArray ? w * v_out[e - kSumValues] : 0.0f);
        }
        const float total = TransposedWarpSum<kSlots>(slot, lane);
        const int e = chunk * 32 + lane;
        if (lane < kSlots && e < S) atomicAdd(&s_sums[j * kStride + e], total);
      }
    }
    __syncthreads();
    for (int e = threadIdx.x; e < batch * S; e += kBlock) {
      const int j = e / S, slot = e - j * S;
      float* sum = &s_sums[j * kStride + slot];
      if (*sum != 0.0f) {
        atomicAdd(&sum_rows[static_cast<std::int64_t>(entries.Id(j)) * S + slot], *sum);
        *sum = 0.0f;
      }
    }
  }
}

__global__ void BackwardGaussianKernel(std::int64_t n, CameraView<float> cam, GaussianParams g, float low_pass,
                                       const std::int32_t* radii, const float* opacities, BlendGradientSums<float> sums,
                                       GaussianGradients out) {
  const std::int64_t i = ThreadIndex();
  if (i < n) BackwardOne(i, cam, g, low_pass, radii, opacities, sums, out);
}

BlendInputs MakeBlendInputs(const ForwardState& s, const GaussianParams& g) {
  BlendInputs in;
  in.width = s.camera.width;
  in.height = s.camera.height;
  in.tiles_x = s.camera.tiles_x();
  in.ranges = s.tile_ranges.data();
  in.ids = s.sorted_ids.data();
  in.means2d = s.means2d.data();
  in.conics = s.conics.data();
  in.opacities = s.opacities.data();
  in.colors = s.colors.data();
  in.depths = s.depths.data();
  in.features = g.features;
  in.feature_dim = g.feature_dim;
  for (int c = 0; c < 3; ++c) in.bg[c] = s.options.background[c];
  return in;
}

}  // namespace

void ForwardCuda(core::Device device, const RenderCamera& camera, const GaussianParams& g, const RenderOptions& options,
                 const RenderOutputs& outputs, ForwardState* s) {
  CCGS_CUDA_CHECK(cudaSetDevice(device.index));
  if (g.count > 0) {
    CheckDevicePointer(g.means, "gaussians.means");
    CheckDevicePointer(g.sh, "gaussians.sh");
    CheckDevicePointer(g.features, "gaussians.features");
  }
  CheckDevicePointer(outputs.color, "outputs.color");
  CheckDevicePointer(outputs.features, "outputs.features");
  CheckDevicePointer(outputs.depth, "outputs.depth");
  CheckDevicePointer(outputs.alpha, "outputs.alpha");
  PrepareForwardState(device, camera, g, options, s);
  RenderWorkspace& ws = EnsureWorkspace(s);
  const std::int64_t n = g.count;
  const int tiles_x = camera.tiles_x(), tiles_y = camera.tiles_y();
  const int tile_count = tiles_x * tiles_y;
  const CameraView<float> cam = ToCameraView<float>(camera);
  StageClock clock(s->profile, device);

  // 1. Projection.
  const ProjectionBuffers<float> proj{s->means2d.data(),   s->conics.data(), s->depths.data(),       s->radii.data(),
                                      s->opacities.data(), s->colors.data(), s->tiles_touched.data()};
  if (n > 0) ProjectKernel<<<Blocks(n), kThreads>>>(n, cam, g, options.low_pass, tiles_x, tiles_y, proj);
  CCGS_CUDA_CHECK(cudaGetLastError());
  clock.Lap("project");

  // 2. Tile lists: prefix sum of the tiles each Gaussian touches, keys, radix sort, ranges.
  std::int32_t m = 0;
  if (n > 0) {
    ws.offsets.Resize(static_cast<std::size_t>(n));
    std::size_t scan_bytes = 0;
    CCGS_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, scan_bytes, s->tiles_touched.data(), ws.offsets.data(),
                                                  static_cast<int>(n)));
    ws.temp.Resize(scan_bytes);
    CCGS_CUDA_CHECK(cub::DeviceScan::InclusiveSum(ws.temp.data(), scan_bytes, s->tiles_touched.data(),
                                                  ws.offsets.data(), static_cast<int>(n)));
    CCGS_CUDA_CHECK(cudaMemcpy(&m, ws.offsets.data() + n - 1, sizeof(m), cudaMemcpyDeviceToHost));
  }
  s->intersection_count = m;
  s->tile_ranges.SetZero();
  s->sorted_ids.Resize(static_cast<std::size_t>(m));
  if (m > 0) {
    ws.keys.Resize(m);
    ws.keys_sorted.Resize(m);
    ws.ids_unsorted.Resize(m);
    DuplicateKernel<<<Blocks(n), kThreads>>>(n, s->means2d.data(), s->radii.data(), s->depths.data(),
                                             ws.offsets.data(), tiles_x, tiles_y, ws.keys.data(),
                                             ws.ids_unsorted.data());
    CCGS_CUDA_CHECK(cudaGetLastError());
    const int end_bit = 32 + TileBits(tile_count);
    std::size_t sort_bytes = 0;
    CCGS_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, sort_bytes, ws.keys.data(), ws.keys_sorted.data(),
                                                    ws.ids_unsorted.data(), s->sorted_ids.data(), m, 0, end_bit));
    ws.temp.Resize(sort_bytes);
    CCGS_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(ws.temp.data(), sort_bytes, ws.keys.data(), ws.keys_sorted.data(),
                                                    ws.ids_unsorted.data(), s->sorted_ids.data(), m, 0, end_bit));
    TileRangesKernel<<<Blocks(m), kThreads>>>(m, ws.keys_sorted.data(), s->tile_ranges.data());
    CCGS_CUDA_CHECK(cudaGetLastError());
  }
  clock.Lap("sort");

  // 3. Blend.
  if (!options.blend) return;
  const BlendInputs in = MakeBlendInputs(*s, g);
  float* ft = s->final_transmittance.data();
  std::int32_t* lc = s->last_contributor.data();
  if (g.feature_dim == 0) {
    BlendForwardKernel<0><<<tile_count, kBlock>>>(in, outputs, ft, lc);
  } else if (g.feature_dim == 16) {
    BlendForwardKernel<16><<<tile_count, kBlock>>>(in, outputs, ft, lc);
  } else {
    BlendForwardKernel<-1><<<tile_count, kBlock>>>(in, outputs, ft, lc);
  }
  CCGS_CUDA_CHECK(cudaGetLastError());
  clock.Lap("blend_forward");
}

void BackwardCuda(const GaussianParams& g, const ForwardState& s, const OutputGradients& og,
                  const GaussianGradients& out) {
  CCGS_CUDA_CHECK(cudaSetDevice(s.device.index));
  RenderWorkspace& ws = WorkspaceOf(s);
  StageClock clock(s.profile, s.device);
  CheckDevicePointer(og.v_color, "output_gradients.v_color");
  CheckDevicePointer(og.v_features, "output_gradients.v_features");
  CheckDevicePointer(out.v_means, "gradients.v_means");
  CheckDevicePointer(out.v_sh, "gradients.v_sh");
  const std::int64_t n = s.count;
  const int C = kFeatureOffset + s.feature_dim;
  ws.blend_sums.Resize(static_cast<std::size_t>(n) * BlendSumStride(C));
  ws.blend_sums.SetZero();
  const int tile_count = s.camera.tiles_x() * s.camera.tiles_y();
  const BlendInputs in = MakeBlendInputs(s, g);
  float* sums = ws.blend_sums.data();
  if (s.feature_dim == 0) {
    BlendBackwardKernel<0><<<tile_count, kBlock>>>(in, s.final_transmittance.data(), s.last_contributor.data(), og, sums);
  } else if (s.feature_dim == 16) {
    BlendBackwardKernel<16><<<tile_count, kBlock>>>(in, s.final_transmittance.data(), s.last_contributor.data(), og, sums);
  } else {
    BlendBackwardKernel<-1><<<tile_count, kBlock>>>(in, s.final_transmittance.data(), s.last_contributor.data(), og, sums);
  }
  CCGS_CUDA_CHECK(cudaGetLastError());
  if (n > 0) {
    const BlendGradientSums<float> chain{sums, C};
    BackwardGaussianKernel<<<Blocks(n), kThreads>>>(n, ToCameraView<float>(s.camera), g, s.options.low_pass,
                                                    s.radii.data(), s.opacities.data(), chain, out);
    CCGS_CUDA_CHECK(cudaGetLastError());
  }
  clock.Lap("backward");
}

BlendWeightCost AddBlendWeightsCuda(const ForwardState& s, const std::int32_t* pixel_class, const ClassSlots& slots) {
  CCGS_CUDA_CHECK(cudaSetDevice(s.device.index));
  CheckDevicePointer(pixel_class, "pixel_class");
  CheckDevicePointer(slots.label, "slots.label");
  BlendWeightCost cost;
  core::Timer timer;
  const int tile_count = s.camera.tiles_x() * s.camera.tiles_y();
  if (s.count > 0 && tile_count > 0) {
    BlendInputs in = MakeBlendInputs(s, GaussianParams{});
    AddBlendWeightsKernel<<<tile_count, kBlock>>>(in, pixel_class, slots);
    CCGS_CUDA_CHECK(cudaGetLastError());
    CCGS_CUDA_CHECK(cudaDeviceSynchronize());
  }
  cost.sum_seconds = timer.Seconds();
  return cost;
}

}  // namespace ccgs::render

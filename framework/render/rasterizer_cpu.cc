// CPU back end: the same tile-based algorithm as the CUDA kernels, with one work item per tile
// (a CUDA block) and a per-pixel loop over the tile's sorted list (a CUDA thread). The maths of
// each element comes from the shared *_impl.h headers.
#include "framework/render/rasterizer_cpu.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/gaussian_impl.h"
#include "framework/render/workspace.h"

namespace ccgs::render {
namespace {

constexpr std::int64_t kGaussianGrain = 256;
template <typename T>
void AtomicAdd(T* target, T value) {
  std::atomic_ref<T>(*target).fetch_add(value, std::memory_order_relaxed);
}

// A tile's Gaussians copied into contiguous arrays, front to back (what a CUDA block stages in
// shared memory), plus the tile-local gradient sums of the backward pass.
template <typename T>
struct TileScratch {
  std::vector<T> mx, my, qa, qb, qc;  // projected mean and conic, structure of arrays
  std::vector<T> opacity;
  std::vector<T> cutoff;
  std::vector<T> values;  // [n, C]
  std::vector<Vec2<T>> v_mean2d;
  std::vector<Sym2<T>> v_conic;
  std::vector<T> v_opacity;
  std::vector<T> v_values;  // [n, C]
  std::vector<char> touched;

  void Gather(const ForwardStateT<T>& s, const T* features, int feature_dim, std::int32_t begin,
              std::int32_t end) {
    const int n = end - begin;
    const int channels = kFeatureOffset + feature_dim;
    for (auto* v : {&mx, &my, &qa, &qb, &qc, &opacity, &cutoff}) v->resize(n);
    values.resize(static_cast<std::size_t>(n) * channels);
    const std::int32_t* ids = s.sorted_ids.data() + begin;
    for (int k = 0; k < n; ++k) {
      const std::int64_t g = ids[k];
      mx[k] = s.means2d.data()[2 * g];
      my[k] = s.means2d.data()[2 * g + 1];
      qa[k] = s.conics.data()[3 * g];
      qb[k] = s.conics.data()[3 * g + 1];
      qc[k] = s.conics.data()[3 * g + 2];
      opacity[k] = s.opacities.data()[g];
      cutoff[k] = SigmaCutoff(opacity[k]);
      T* v = values.data() + static_cast<std::size_t>(k) * channels;
      v[0] = s.colors.data()[3 * g];
      v[1] = s.colors.data()[3 * g + 1];
      v[2] = s.colors.data()[3 * g + 2];
      v[kDepthChannel] = s.depths.data()[g];
      for (int d = 0; d < feature_dim; ++d) v[kFeatureOffset + d] = features[g * feature_dim + d];
    }
  }
  void ZeroGradients(int n, int channels) {
    v_mean2d.assign(n, Vec2<T>{T(0), T(0)});
    v_conic.assign(n, Sym2<T>{T(0), T(0), T(0)});
    v_opacity.assign(n, T(0));
    v_values.assign(static_cast<std::size_t>(n) * channels, T(0));
    touched.assign(n, 0);
  }
  Vec2<T> Mean(int k) const { return {mx[k], my[k]}; }
  Sym2<T> Conic(int k) const { return {qa[k], qb[k], qc[k]}; }

  // Bit j is set when Gaussian begin + j (end - begin <= 64) may contribute at pixel (px, py): a
  // branch-free, vectorised pre-test against the conservative SigmaCutoff. The exact
  // per-element test (AlphaFromSigma) still decides; this only saves evaluating it where it
  // must fail (most entries of a tile list miss most of the tile's pixels).
  std::uint64_t PreTest(int begin, int end, T px, T py) const {
    const T* __restrict ax = mx.data();
    const T* __restrict ay = my.data();
    const T* __restrict a = qa.data();
    const T* __restrict b = qb.data();
    const T* __restrict c = qc.data();
    const T* __restrict cut = cutoff.data();
    std::uint64_t mask = 0;
    int k = begin;
#if defined(__SSE2__)
    if constexpr (std::is_same_v<T, float>) {
      const __m128 vpx = _mm_set1_ps(px), vpy = _mm_set1_ps(py), half = _mm_set1_ps(0.5f), zero = _mm_setzero_ps();
      for (; k + 4 <= end; k += 4) {
        const __m128 dx = _mm_sub_ps(_mm_loadu_ps(ax + k), vpx);
        const __m128 dy = _mm_sub_ps(_mm_loadu_ps(ay + k), vpy);
        const __m128 quad = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(a + k), dx), dx),
                                       _mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(c + k), dy), dy));
        const __m128 sigma = _mm_add_ps(_mm_mul_ps(half, quad), _mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(b + k), dx), dy));
        const __m128 ok = _mm_and_ps(_mm_cmpge_ps(sigma, zero), _mm_cmple_ps(sigma, _mm_loadu_ps(cut + k)));
        mask |= static_cast<std::uint64_t>(_mm_movemask_ps(ok)) << (k - begin);
      }
    }
#endif
    for (; k < end; ++k) {
      const T dx = ax[k] - px, dy = ay[k] - py;
      const T sigma = T(0.5) * (a[k] * dx * dx + c[k] * dy * dy) + b[k] * dx * dy;
      mask |= static_cast<std::uint64_t>((sigma >= T(0)) & (sigma <= cut[k])) << (k - begin);
    }
    return mask;
  }
};

// Tile scratch kept between calls: fresh buffers each call would be page-faulted in again every
// iteration (they reach megabytes for long tile lists). A chunk of tiles borrows one.
template <typename T>
class ScratchPool {
 public:
  std::unique_ptr<TileScratch<T>> Take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<TileScratch<T>>();
    std::unique_ptr<TileScratch<T>> s = std::move(free_.back());
    free_.pop_back();
    return s;
  }
  void Give(std::unique_ptr<TileScratch<T>> s) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(s));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<TileScratch<T>>> free_;
};

template <typename T>
ScratchPool<T>& Pool() {
  static ScratchPool<T>* pool = new ScratchPool<T>();  // never destroyed: workers may outlive statics
  return *pool;
}

// Runs body(tile, scratch) for every tile, one scratch per chunk of tiles.
template <typename T, typename Body>
void ForEachTile(int tile_count, const Body& body) {
  core::ParallelForRange(tile_count, 1, [&](std::int64_t begin, std::int64_t end) {
    std::unique_ptr<TileScratch<T>> scratch = Pool<T>().Take();
    for (std::int64_t t = begin; t < end; ++t) body(t, *scratch);
    Pool<T>().Give(std::move(scratch));
  });
}

constexpr int kChunk = 64;  // Gaussians pre-tested at a time per pixel

// Forward blend of one tile. kFixedChannels > 0 fixes C at compile time (vectorised channel
// loops for the common layouts); 0 takes `channels` at run time.
template <typename T, int kFixedChannels>
void BlendTileForward(const TileScratch<T>& tile, int count, int channels, int x0, int y0, int width, int height,
                      const T* bg, const RenderOutputsT<T>& outputs, T* final_transmittance,
                      std::int32_t* last_contributor) {
  const int C = kFixedChannels > 0 ? kFixedChannels : channels;
  const int D = C - kFeatureOffset;
  for (int py = y0; py < std::min(height, y0 + kTileSize); ++py)
    for (int px = x0; px < std::min(width, x0 + kTileSize); ++px) {
      T acc[kFixedChannels > 0 ? kFixedChannels : kMaxChannels];
      for (int c = 0; c < C; ++c) acc[c] = T(0);
      T trans = T(1);
      int last = 0;
      bool done = false;
      const T fx = T(px), fy = T(py);
      for (int base = 0; base < count && !done; base += kChunk) {
        const int stop = std::min(count, base + kChunk);
        for (std::uint64_t mask = tile.PreTest(base, stop, fx, fy); mask != 0; mask &= mask - 1) {
          const int k = base + __builtin_ctzll(mask);  // front to back
          T alpha, vis;
          if (!AlphaFromSigma(tile.opacity[k], GaussianSigma(tile.Mean(k), tile.Conic(k), fx, fy), &alpha, &vis))
            continue;
          const T next = trans * (T(1) - alpha);
          if (next < T(kMinTransmittance)) {
            done = true;
            break;
          }
          const T w = alpha * trans;
          const T* v = tile.values.data() + static_cast<std::size_t>(k) * C;
          for (int c = 0; c < C; ++c) acc[c] += w * v[c];
          trans = next;
          last = k + 1;
        }
      }
      const std::size_t pix = static_cast<std::size_t>(py) * width + px;
      final_transmittance[pix] = trans;
      last_contributor[pix] = last;
      if (outputs.color)
        for (int c = 0; c < 3; ++c) outputs.color[pix * 3 + c] = acc[c] + trans * bg[c];
      if (outputs.depth) outputs.depth[pix] = acc[kDepthChannel];
      if (outputs.alpha) outputs.alpha[pix] = T(1) - trans;
      if (outputs.features)
        for (int d = 0; d < D; ++d) outputs.features[pix * D + d] = acc[kFeatureOffset + d];
    }
}

// Backward blend of one tile: each pixel walks its list back to front from its last contributor,
// recovering the transmittance by division, and adds into the tile-local gradient sums.
template <typename T, int kFixedChannels>
void BlendTileBackward(TileScratch<T>& tile, int channels, int x0, int y0, int width, int height, const T* bg,
                       const ForwardStateT<T>& s, const OutputGradientsT<T>& og) {
  constexpr int kArray = kFixedChannels > 0 ? kFixedChannels : kMaxChannels;
  const int C = kFixedChannels > 0 ? kFixedChannels : channels;
  const int D = C - kFeatureOffset;
  for (int py = y0; py < std::min(height, y0 + kTileSize); ++py)
    for (int px = x0; px < std::min(width, x0 + kTileSize); ++px) {
      const std::size_t pix = static_cast<std::size_t>(py) * width + px;
      const int last = s.last_contributor.data()[pix];
      if (last == 0) continue;
      T v_out[kArray];
      for (int c = 0; c < 3; ++c) v_out[c] = og.v_color ? og.v_color[pix * 3 + c] : T(0);
      v_out[kDepthChannel] = og.v_depth ? og.v_depth[pix] : T(0);
      for (int d = 0; d < D; ++d) v_out[kFeatureOffset + d] = og.v_features ? og.v_features[pix * D + d] : T(0);
      bool any = false;
      for (int c = 0; c < C; ++c) any = any || v_out[c] != T(0);
      const T v_alpha_out = og.v_alpha ? og.v_alpha[pix] : T(0);
      if (!any && v_alpha_out == T(0)) continue;
      const T t_final = s.final_transmittance.data()[pix];
      // Gradient w.r.t. T_final (through the background colour and alpha = 1 - T_final).
      const T v_t_final = bg[0] * v_out[0] + bg[1] * v_out[1] + bg[2] * v_out[2] - v_alpha_out;
      BlendBackwardWalk<T> walk{t_final, T(0), T(0), T(0)};
      const T fx = T(px), fy = T(py);
      for (int top = last; top > 0; top -= kChunk) {
        const int base = std::max(0, top - kChunk);
        for (std::uint64_t mask = tile.PreTest(base, top, fx, fy); mask != 0;) {
          const int bit = 63 - __builtin_clzll(mask);  // back to front
          mask &= ~(std::uint64_t(1) << bit);
          const int k = base + bit;
          T alpha, vis;
          if (!AlphaFromSigma(tile.opacity[k], GaussianSigma(tile.Mean(k), tile.Conic(k), fx, fy), &alpha, &vis))
            continue;
          const T* v = tile.values.data() + static_cast<std::size_t>(k) * C;
          T value_dot = T(0);
          for (int c = 0; c < C; ++c) value_dot += v[c] * v_out[c];
          T w;
          const T v_alpha = BlendStepBackward(&walk, alpha, value_dot, t_final, v_t_final, &w);
          T* v_v = tile.v_values.data() + static_cast<std::size_t>(k) * C;
          for (int c = 0; c < C; ++c) v_v[c] += w * v_out[c];
          GaussianAlphaBackward(tile.Mean(k), tile.Conic(k), tile.opacity[k], fx, fy, vis, v_alpha, &tile.v_mean2d[k],
                                &tile.v_conic[k], &tile.v_opacity[k]);
          tile.touched[k] = 1;
        }
      }
    }
}

// Counting sort of (Gaussian, tile) pairs by tile, then a stable sort by depth within each tile:
// the same order as a radix sort of (tile, depth) keys laid out in Gaussian order.
template <typename T>
void BinAndSort(ForwardStateT<T>* s) {
  const int tiles_x = s->camera.tiles_x(), tiles_y = s->camera.tiles_y();
  const int tile_count = tiles_x * tiles_y;
  const std::int64_t n = s->count;
  const T* means2d = s->means2d.data();
  const std::int32_t* radii = s->radii.data();
  std::int32_t* ranges = s->tile_ranges.data();
  std::vector<std::int64_t> counts(tile_count + 1, 0);
  for (std::int64_t i = 0; i < n; ++i) {
    if (radii[i] == 0) continue;
    int x0, y0, x1, y1;
    TileRect(Vec2<T>{means2d[2 * i], means2d[2 * i + 1]}, radii[i], tiles_x, tiles_y, kTileSize, &x0, &y0, &x1, &y1);
    for (int ty = y0; ty < y1; ++ty)
      for (int tx = x0; tx < x1; ++tx) ++counts[ty * tiles_x + tx];
  }
  std::int64_t total = 0;
  for (int t = 0; t < tile_count; ++t) {
    const std::int64_t c = counts[t];
    counts[t] = total;
    total += c;
  }
  CCGS_CHECK(total < (std::int64_t(1) << 31),
             "render: " << total << " Gaussian-tile intersections exceed the 2^31 the tile lists address");
  s->intersection_count = total;
  s->sorted_ids.Resize(static_cast<std::size_t>(total));
  std::int32_t* ids = s->sorted_ids.data();
  for (int t = 0; t < tile_count; ++t) ranges[2 * t] = static_cast<std::int32_t>(counts[t]);
  for (std::int64_t i = 0; i < n; ++i) {
    if (radii[i] == 0) continue;
    int x0, y0, x1, y1;
    TileRect(Vec2<T>{means2d[2 * i], means2d[2 * i + 1]}, radii[i], tiles_x, tiles_y, kTileSize, &x0, &y0, &x1, &y1);
    for (int ty = y0; ty < y1; ++ty)
      for (int tx = x0; tx < x1; ++tx) ids[counts[ty * tiles_x + tx]++] = static_cast<std::int32_t>(i);
  }
  for (int t = 0; t < tile_count; ++t) ranges[2 * t + 1] = static_cast<std::int32_t>(counts[t]);
  const T* depths = s->depths.data();
  core::ParallelFor(tile_count, [&](std::int64_t t) {
    std::stable_sort(ids + ranges[2 * t], ids + ranges[2 * t + 1],
                     [depths](std::int32_t a, std::int32_t b) { return depths[a] < depths[b]; });
  });
}

}  // namespace

template <typename T>
void ForwardCpu(const RenderCamera& camera, const GaussianParamsT<T>& g, const RenderOptions& options,
                const RenderOutputsT<T>& outputs, ForwardStateT<T>* s) {
  PrepareForwardState(core::Device{}, camera, g, options, s);
  if constexpr (std::is_same_v<T, float>) EnsureWorkspace(s);
  const std::int64_t n = g.count;

  const CameraView<T> cam = ToCameraView<T>(camera);
  const T low_pass = T(options.low_pass);
  const int tiles_x = camera.tiles_x(), tiles_y = camera.tiles_y();

  // 1. Projection, opacity and view-dependent colour, per Gaussian.
  const ProjectionBuffers<T> proj{s->means2d.data(),   s->conics.data(), s->depths.data(),       s->radii.data(),
                                  s->opacities.data(), s->colors.data(), s->tiles_touched.data()};
  core::ParallelFor(
      n, [&](std::int64_t i) { ProjectOne(i, cam, g, low_pass, tiles_x, tiles_y, proj); }, kGaussianGrain);

  // 2. Tile lists, front to back.
  BinAndSort(s);

  // 3. Blend, one tile per work item, one pixel at a time over the tile's list.
  const int width = camera.width, height = camera.height;
  const int D = g.feature_dim;
  const int C = kFeatureOffset + D;
  const T bg[3] = {T(options.background[0]), T(options.background[1]), T(options.background[2])};
  ForEachTile<T>(tiles_x * tiles_y, [&](std::int64_t t, TileScratch<T>& tile) {
    const std::int32_t begin = s->tile_ranges.data()[2 * t], end = s->tile_ranges.data()[2 * t + 1];
    tile.Gather(*s, g.features, D, begin, end);
    const int x0 = static_cast<int>(t % tiles_x) * kTileSize, y0 = static_cast<int>(t / tiles_x) * kTileSize;
    T* ft = s->final_transmittance.data();
    std::int32_t* lc = s->last_contributor.data();
    switch (C) {
      case kFeatureOffset:
        BlendTileForward<T, kFeatureOffset>(tile, end - begin, C, x0, y0, width, height, bg, outputs, ft, lc);
        break;
      case kFeatureOffset + 16:
        BlendTileForward<T, kFeatureOffset + 16>(tile, end - begin, C, x0, y0, width, height, bg, outputs, ft, lc);
        break;
      default:
        BlendTileForward<T, 0>(tile, end - begin, C, x0, y0, width, height, bg, outputs, ft, lc);
    }
  });
}

template <typename T>
void BackwardCpu(const GaussianParamsT<T>& g, const ForwardStateT<T>& s, const OutputGradientsT<T>& og,
                 const GaussianGradientsT<T>& out) {
  const std::int64_t n = s.count;
  const int D = s.feature_dim;
  const int C = kFeatureOffset + D;
  const int width = s.camera.width, height = s.camera.height;
  const int tiles_x = s.camera.tiles_x(), tiles_y = s.camera.tiles_y();
  const T bg[3] = {T(s.options.background[0]), T(s.options.background[1]), T(s.options.background[2])};

  // Per-Gaussian sums over all pixels (tiles add into them atomically, once per tile). The float
  // path keeps them in the state's workspace across calls; double (tests only) allocates.
  std::vector<T> local_sums;
  T* sum_mean2d;
  T* sum_conic;
  T* sum_opacity;
  T* sum_values;
  const std::size_t un = static_cast<std::size_t>(n);
  if constexpr (std::is_same_v<T, float>) {
    CCGS_CHECK(s.workspace, "render::Backward: the state was not filled by render::Forward");
    RenderWorkspace& ws = *s.workspace;
    ws.sum_mean2d.Resize(un * 2);
    ws.sum_conic.Resize(un * 3);
    ws.sum_opacity.Resize(un);
    ws.sum_values.Resize(un * C);
    for (auto* a : {&ws.sum_mean2d, &ws.sum_conic, &ws.sum_opacity, &ws.sum_values}) a->SetZero();
    sum_mean2d = ws.sum_mean2d.data();
    sum_conic = ws.sum_conic.data();
    sum_opacity = ws.sum_opacity.data();
    sum_values = ws.sum_values.data();
  } else {
    local_sums.assign(un * (6 + C), T(0));
    sum_mean2d = local_sums.data();
    sum_conic = sum_mean2d + un * 2;
    sum_opacity = sum_conic + un * 3;
    sum_values = sum_opacity + un;
  }

  // 1. Blend backward, one tile per work item.
  ForEachTile<T>(tiles_x * tiles_y, [&](std::int64_t t, TileScratch<T>& tile) {
    const std::int32_t begin = s.tile_ranges.data()[2 * t], end = s.tile_ranges.data()[2 * t + 1];
    if (end == begin) return;
    tile.Gather(s, g.features, D, begin, end);
    tile.ZeroGradients(end - begin, C);
    const int x0 = static_cast<int>(t % tiles_x) * kTileSize, y0 = static_cast<int>(t / tiles_x) * kTileSize;
    switch (C) {
      case kFeatureOffset:
        BlendTileBackward<T, kFeatureOffset>(tile, C, x0, y0, width, height, bg, s, og);
        break;
      case kFeatureOffset + 16:
        BlendTileBackward<T, kFeatureOffset + 16>(tile, C, x0, y0, width, height, bg, s, og);
        break;
      default:
        BlendTileBackward<T, 0>(tile, C, x0, y0, width, height, bg, s, og);
    }
    const std::int32_t* ids = s.sorted_ids.data() + begin;
    for (int k = 0; k < end - begin; ++k) {
      if (!tile.touched[k]) continue;
      const std::int64_t i = ids[k];
      AtomicAdd(&sum_mean2d[2 * i], tile.v_mean2d[k].x);
      AtomicAdd(&sum_mean2d[2 * i + 1], tile.v_mean2d[k].y);
      AtomicAdd(&sum_conic[3 * i], tile.v_conic[k].a);
      AtomicAdd(&sum_conic[3 * i + 1], tile.v_conic[k].b);
      AtomicAdd(&sum_conic[3 * i + 2], tile.v_conic[k].c);
      AtomicAdd(&sum_opacity[i], tile.v_opacity[k]);
      for (int c = 0; c < C; ++c)
        AtomicAdd(&sum_values[i * C + c], tile.v_values[static_cast<std::size_t>(k) * C + c]);
    }
  });

  // 2. Per Gaussian: through colour (SH), opacity (sigmoid), projection and covariance.
  const CameraView<T> cam = ToCameraView<T>(s.camera);
  const T low_pass = T(s.options.low_pass);
  const BlendGradientSums<T> sums{sum_mean2d, sum_conic, sum_opacity, sum_values, C};
  core::ParallelFor(
      n, [&](std::int64_t i) { BackwardOne(i, cam, g, low_pass, s.radii.data(), s.opacities.data(), sums, out); },
      kGaussianGrain);
}

template void ForwardCpu(const RenderCamera&, const GaussianParamsT<float>&, const RenderOptions&,
                         const RenderOutputsT<float>&, ForwardStateT<float>*);
template void ForwardCpu(const RenderCamera&, const GaussianParamsT<double>&, const RenderOptions&,
                         const RenderOutputsT<double>&, ForwardStateT<double>*);
template void BackwardCpu(const GaussianParamsT<float>&, const ForwardStateT<float>&,
                          const OutputGradientsT<float>&, const GaussianGradientsT<float>&);
template void BackwardCpu(const GaussianParamsT<double>&, const ForwardStateT<double>&,
                          const OutputGradientsT<double>&, const GaussianGradientsT<double>&);

}  // namespace ccgs::render

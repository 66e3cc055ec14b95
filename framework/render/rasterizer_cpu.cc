// CPU back end: the same tile-based algorithm as the CUDA kernels, with one work item per tile
// (a CUDA block) and a per-pixel loop over the tile's sorted list (a CUDA thread). The maths of
// each element comes from the shared *_impl.h headers.
#include "framework/render/rasterizer_cpu.h"

#include "framework/render/stage_clock.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/class_slots_impl.h"
#include "framework/render/gaussian_impl.h"
#include "framework/render/workspace.h"

namespace ccgs::render {
namespace {

constexpr std::int64_t kGaussianGrain = 256;

// Bit j is set when entry begin + j (end - begin <= 64) of the SoA arrays may contribute at pixel
// (px, py): a branch-free, vectorised pre-test against the conservative SigmaCutoff. The exact
// per-element test (AlphaFromSigma) still decides; this only saves evaluating it where it must
// fail (most entries of a tile list miss most of the tile's pixels).
template <typename T>
inline __attribute__((always_inline)) std::uint64_t PreTest(const T* __restrict ax, const T* __restrict ay,
                                                            const T* __restrict a, const T* __restrict b,
                                                            const T* __restrict c, const T* __restrict cut, int begin,
                                                            int end, T px, T py) {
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

// Pixels of a tile are handled in kSubSize x kSubSize blocks; each block pre-tests only the
// entries whose cutoff ellipse may reach it.
constexpr int kSubSize = 4;
constexpr int kSubPerRow = kTileSize / kSubSize;
constexpr int kSubCount = kSubPerRow * kSubPerRow;
static_assert(kTileSize % kSubSize == 0);

// A tile's Gaussians copied into contiguous arrays, front to back (what a CUDA block stages in
// shared memory), and its 4x4 sub-block lists. Forward builds one per tile and keeps it in the
// state's workspace; Backward of the same state blends over the same lists.
template <typename T>
struct TileList {
  std::vector<T> mx, my, qa, qb, qc;  // projected mean and conic, structure of arrays
  std::vector<T> opacity;
  std::vector<T> cutoff;
  std::vector<T> values;  // [n, C]
  std::vector<int> rects;                         // [n, 4] sub-block columns and rows each entry meets
  int sub_begin[kSubCount + 1];                   // sub-block q lists positions [sub_begin[q], sub_begin[q + 1])
  std::vector<std::int32_t> sub_ids;              // tile-list entry of each position
  std::vector<T> smx, smy, sqa, sqb, sqc, scut;  // SoA copies per position

  int size() const { return static_cast<int>(mx.size()); }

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
  Vec2<T> Mean(int k) const { return {mx[k], my[k]}; }
  Sym2<T> Conic(int k) const { return {qa[k], qb[k], qc[k]}; }

  // The entries of each sub-block of the tile at (x0, y0), in tile-list order (front to back),
  // with their SoA copies: an entry is listed where the bounding box of its ellipse
  // sigma <= cutoff (widened to cover float rounding of sigma) meets the block. A superset of
  // what PreTest passes, so it only removes entries that would fail it.
  void BuildSubBlocks(int n, int x0, int y0) {
    rects.resize(static_cast<std::size_t>(n) * 4);
    int counts[kSubCount + 1] = {};
    for (int k = 0; k < n; ++k) {
      int* r = rects.data() + 4 * k;
      r[0] = 0, r[1] = kSubPerRow - 1, r[2] = 0, r[3] = kSubPerRow - 1;  // block columns, rows (inclusive)
      const T a = qa[k], b = qb[k], c = qc[k], cut = cutoff[k];
      if (!(cut >= T(0))) {
        r[0] = 1, r[1] = 0;  // never passes PreTest
        continue;
      }
      // Bounded only for a well-conditioned positive-definite conic, where float sigma (and this
      // determinant) is accurate to far better than the widening; otherwise the entry goes to
      // every block.
      const T det = a * c - b * b, tr = a + c;
      if (a > T(0) && c > T(0) && det > T(0) && tr * tr < T(1e4) * det) {
        constexpr T kLo = T(-1), kHi = T(kSubPerRow), kInv = T(1) / T(kSubSize);
        const T scale = T(2) * cut / det;
        const T rx = std::sqrt(scale * c) * T(1.01) + T(0.01);
        const T ry = std::sqrt(scale * a) * T(1.01) + T(0.01);
        const T fx = mx[k] - T(x0), fy = my[k] - T(y0);
        r[0] = std::max(0, static_cast<int>(std::floor(std::clamp((fx - rx) * kInv, kLo, kHi))));
        r[1] = std::min(kSubPerRow - 1, static_cast<int>(std::floor(std::clamp((fx + rx) * kInv, kLo, kHi))));
        r[2] = std::max(0, static_cast<int>(std::floor(std::clamp((fy - ry) * kInv, kLo, kHi))));
        r[3] = std::min(kSubPerRow - 1, static_cast<int>(std::floor(std::clamp((fy + ry) * kInv, kLo, kHi))));
      }
      for (int by = r[2]; by <= r[3]; ++by)
        for (int bx = r[0]; bx <= r[1]; ++bx) ++counts[by * kSubPerRow + bx];
    }
    int total = 0;
    for (int q = 0; q < kSubCount; ++q) {
      sub_begin[q] = total;
      total += counts[q];
      counts[q] = sub_begin[q];
    }
    sub_begin[kSubCount] = total;
    for (auto* v : {&smx, &smy, &sqa, &sqb, &sqc, &scut}) v->resize(total);
    sub_ids.resize(total);
    for (int k = 0; k < n; ++k) {
      const int* r = rects.data() + 4 * k;
      for (int by = r[2]; by <= r[3]; ++by)
        for (int bx = r[0]; bx <= r[1]; ++bx) {
          const int j = counts[by * kSubPerRow + bx]++;
          sub_ids[j] = k;
          smx[j] = mx[k], smy[j] = my[k], sqa[j] = qa[k], sqb[j] = qb[k], sqc[j] = qc[k], scut[j] = cutoff[k];
        }
    }
  }
  // PreTest over positions [begin, end) of the sub-block lists.
  std::uint64_t SubPreTest(int begin, int end, T px, T py) const {
    return PreTest(smx.data(), smy.data(), sqa.data(), sqb.data(), sqc.data(), scut.data(), begin, end, px, py);
  }
};

// The tile-local gradient sums of the backward pass, added into the chunk's slab once the tile is done.
template <typename T>
struct TileGradients {
  std::vector<Vec2<T>> v_mean2d;
  std::vector<Sym2<T>> v_conic;
  std::vector<T> v_opacity;
  std::vector<T> v_values;  // [n, C]
  std::vector<char> touched;

  void Zero(int n, int channels) {
    v_mean2d.assign(n, Vec2<T>{T(0), T(0)});
    v_conic.assign(n, Sym2<T>{T(0), T(0), T(0)});
    v_opacity.assign(n, T(0));
    v_values.assign(static_cast<std::size_t>(n) * channels, T(0));
    touched.assign(n, 0);
  }
};

// Gradient scratch kept between calls: fresh buffers each call would be page-faulted in again
// every iteration (they reach megabytes for long tile lists). A chunk of tiles borrows one.
template <typename T>
class GradientPool {
 public:
  std::unique_ptr<TileGradients<T>> Take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<TileGradients<T>>();
    std::unique_ptr<TileGradients<T>> g = std::move(free_.back());
    free_.pop_back();
    return g;
  }
  void Give(std::unique_ptr<TileGradients<T>> g) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(g));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<TileGradients<T>>> free_;
};

template <typename T>
GradientPool<T>& Pool() {
  static GradientPool<T>* pool = new GradientPool<T>();  // never destroyed: workers may outlive statics
  return *pool;
}

constexpr int kChunk = 64;  // Gaussians pre-tested at a time per pixel

// Forward blend of one tile. kFixedChannels > 0 fixes C at compile time (vectorised channel
// loops for the common layouts); 0 takes `channels` at run time.
template <typename T, int kFixedChannels>
void BlendTileForward(const TileList<T>& tile, int count, int channels, int x0, int y0, int width, int height,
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
      const int q = ((py - y0) / kSubSize) * kSubPerRow + (px - x0) / kSubSize;
      const int list_end = tile.sub_begin[q + 1];
      for (int base = tile.sub_begin[q]; base < list_end && !done; base += kChunk) {
        const int stop = std::min(list_end, base + kChunk);
        for (std::uint64_t mask = tile.SubPreTest(base, stop, fx, fy); mask != 0; mask &= mask - 1) {
          const int k = tile.sub_ids[base + __builtin_ctzll(mask)];  // front to back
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
void BlendTileBackward(const TileList<T>& tile, TileGradients<T>& grad, int channels, int x0, int y0, int width,
                       int height, const T* bg, const ForwardStateT<T>& s, const OutputGradientsT<T>& og) {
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
      const int q = ((py - y0) / kSubSize) * kSubPerRow + (px - x0) / kSubSize;
      const int list_begin = tile.sub_begin[q];
      // Positions of the block's list in front of the last contributor (entries < last).
      const int list_top = static_cast<int>(
          std::lower_bound(tile.sub_ids.data() + list_begin, tile.sub_ids.data() + tile.sub_begin[q + 1], last) -
          tile.sub_ids.data());
      for (int top = list_top; top > list_begin; top -= kChunk) {
        const int base = std::max(list_begin, top - kChunk);
        for (std::uint64_t mask = tile.SubPreTest(base, top, fx, fy); mask != 0;) {
          const int bit = 63 - __builtin_clzll(mask);  // back to front
          mask &= ~(std::uint64_t(1) << bit);
          const int k = tile.sub_ids[base + bit];
          T alpha, vis;
          if (!AlphaFromSigma(tile.opacity[k], GaussianSigma(tile.Mean(k), tile.Conic(k), fx, fy), &alpha, &vis))
            continue;
          const T* v = tile.values.data() + static_cast<std::size_t>(k) * C;
          T value_dot = T(0);
          if constexpr (kFixedChannels > 0 && kFixedChannels % 4 == 0) {
            // Four interleaved partial sums: one SIMD multiply-add per 4 channels instead of a
            // serial chain of C dependent adds.
            T part[4] = {T(0), T(0), T(0), T(0)};
            for (int c = 0; c < C; c += 4)
              for (int l = 0; l < 4; ++l) part[l] += v[c + l] * v_out[c + l];
            value_dot = (part[0] + part[1]) + (part[2] + part[3]);
          } else {
            for (int c = 0; c < C; ++c) value_dot += v[c] * v_out[c];
          }
          T w;
          const T v_alpha = BlendStepBackward(&walk, alpha, value_dot, t_final, v_t_final, &w);
          T* v_v = grad.v_values.data() + static_cast<std::size_t>(k) * C;
          for (int c = 0; c < C; ++c) v_v[c] += w * v_out[c];
          GaussianAlphaBackward(tile.Mean(k), tile.Conic(k), tile.opacity[k], fx, fy, vis, v_alpha, &grad.v_mean2d[k],
                                &grad.v_conic[k], &grad.v_opacity[k]);
          grad.touched[k] = 1;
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
struct CpuTileLists {
  std::vector<TileList<T>> tiles;  // [tiles_y * tiles_x]
};

namespace {

// The tile lists of the state's workspace (created with the workspace on first use).
template <typename T>
CpuTileLists<T>& TileListsOf(ForwardStateT<T>* s) {
  if constexpr (std::is_same_v<T, float>) {
    EnsureWorkspace(s);
  } else if (!s->workspace) {
    s->workspace = std::make_shared<RenderWorkspace>(core::Device{});
  }
  RenderWorkspace& w = *s->workspace;
  std::shared_ptr<CpuTileLists<T>>* lists;
  if constexpr (std::is_same_v<T, float>) {
    lists = &w.cpu_tile_lists;
  } else {
    lists = &w.cpu_tile_lists_double;
  }
  if (!*lists) *lists = std::make_shared<CpuTileLists<T>>();
  return **lists;
}

// The lists the Forward that filled `s` built.
template <typename T>
const CpuTileLists<T>& ForwardTileLists(const ForwardStateT<T>& s) {
  const CpuTileLists<T>* lists = nullptr;
  if (s.workspace) {
    if constexpr (std::is_same_v<T, float>) {
      lists = s.workspace->cpu_tile_lists.get();
    } else {
      lists = s.workspace->cpu_tile_lists_double.get();
    }
  }
  CCGS_CHECK(lists && lists->tiles.size() == static_cast<std::size_t>(s.camera.tiles_x()) * s.camera.tiles_y(),
             "render::Backward: the state was not filled by render::Forward on the CPU");
  return *lists;
}

}  // namespace

template <typename T>
void ForwardCpu(const RenderCamera& camera, const GaussianParamsT<T>& g, const RenderOptions& options,
                const RenderOutputsT<T>& outputs, ForwardStateT<T>* s) {
  PrepareForwardState(core::Device{}, camera, g, options, s);
  const std::int64_t n = g.count;
  StageClock clock(s->profile, core::Device{});

  const CameraView<T> cam = ToCameraView<T>(camera);
  const T low_pass = T(options.low_pass);
  const int tiles_x = camera.tiles_x(), tiles_y = camera.tiles_y();

  // 1. Projection, opacity and view-dependent colour, per Gaussian.
  const ProjectionBuffers<T> proj{s->means2d.data(),   s->conics.data(), s->depths.data(),       s->radii.data(),
                                  s->opacities.data(), s->colors.data(), s->tiles_touched.data()};
  core::ParallelFor(
      n, [&](std::int64_t i) { ProjectOne(i, cam, g, low_pass, tiles_x, tiles_y, proj); }, kGaussianGrain);
  clock.Lap("project");

  // 2. Tile lists, front to back.
  BinAndSort(s);
  clock.Lap("sort");

  // 3. Blend, one tile per work item, one pixel at a time over the tile's list. Without the blend
  // the gathered lists are not kept either: SumBlendWeights gathers each tile as it goes.
  if (!options.blend) {
    if constexpr (std::is_same_v<T, float>) EnsureWorkspace(s);  // for AddBlendWeights' sums
    return;
  }
  const int width = camera.width, height = camera.height;
  const int D = g.feature_dim;
  const int C = kFeatureOffset + D;
  const T bg[3] = {T(options.background[0]), T(options.background[1]), T(options.background[2])};
  CpuTileLists<T>& lists = TileListsOf(s);
  lists.tiles.resize(static_cast<std::size_t>(tiles_x) * tiles_y);  // keeps the buffers of earlier calls
  core::ParallelForRange(tiles_x * tiles_y, 1, [&](std::int64_t chunk_begin, std::int64_t chunk_end) {
    for (std::int64_t t = chunk_begin; t < chunk_end; ++t) {
      TileList<T>& tile = lists.tiles[t];
      const std::int32_t begin = s->tile_ranges.data()[2 * t], end = s->tile_ranges.data()[2 * t + 1];
      tile.Gather(*s, g.features, D, begin, end);
      const int x0 = static_cast<int>(t % tiles_x) * kTileSize, y0 = static_cast<int>(t / tiles_x) * kTileSize;
      tile.BuildSubBlocks(end - begin, x0, y0);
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
    }
  });
  clock.Lap("blend_forward");
}

template <typename T>
void BackwardCpu(const GaussianParamsT<T>& g, const ForwardStateT<T>& s, const OutputGradientsT<T>& og,
                 const GaussianGradientsT<T>& out) {
  const std::int64_t n = s.count;
  const int D = s.feature_dim;
  const int C = kFeatureOffset + D;
  StageClock clock(s.profile, core::Device{});
  const int width = s.camera.width, height = s.camera.height;
  const int tiles_x = s.camera.tiles_x(), tiles_y = s.camera.tiles_y();
  const T bg[3] = {T(s.options.background[0]), T(s.options.background[1]), T(s.options.background[2])};

  // Per-Gaussian sums over all pixels. Each concurrently running chunk of tiles adds into its own
  // slab (no atomics, no sharing of cache lines between threads); the slabs are summed into the
  // first afterwards. The float path keeps the slabs in the state's workspace across calls (no
  // page faults in steady state); double (tests only) allocates.
  const std::size_t un = static_cast<std::size_t>(n);
  const int stride = BlendSumStride(C);
  const std::size_t slab_size = un * stride;
  std::vector<std::unique_ptr<std::vector<T>>> local_slabs;
  std::vector<std::unique_ptr<std::vector<T>>>* slabs = &local_slabs;
  if constexpr (std::is_same_v<T, float>) {
    CCGS_CHECK(s.workspace, "render::Backward: the state was not filled by render::Forward");
    slabs = &s.workspace->cpu_slabs;
  }
  std::mutex slab_mutex;
  std::vector<int> free_slabs;
  int slabs_used = 0;
  auto take_slab = [&]() -> T* {
    std::lock_guard<std::mutex> lock(slab_mutex);
    int id;
    if (!free_slabs.empty()) {
      id = free_slabs.back();
      free_slabs.pop_back();
      return (*slabs)[id]->data();
    }
    id = slabs_used++;
    if (id >= static_cast<int>(slabs->size())) slabs->push_back(std::make_unique<std::vector<T>>());
    std::vector<T>& slab = *(*slabs)[id];
    slab.assign(slab_size, T(0));  // keeps the capacity of earlier calls
    return slab.data();
  };
  auto give_slab = [&](T* data) {
    std::lock_guard<std::mutex> lock(slab_mutex);
    for (int id = 0; id < slabs_used; ++id)
      if ((*slabs)[id]->data() == data) free_slabs.push_back(id);
  };

  // 1. Blend backward, one tile per work item, over the lists Forward built.
  const CpuTileLists<T>& lists = ForwardTileLists(s);
  core::ParallelForRange(tiles_x * tiles_y, 1, [&](std::int64_t chunk_begin, std::int64_t chunk_end) {
    std::unique_ptr<TileGradients<T>> scratch = Pool<T>().Take();
    TileGradients<T>& grad = *scratch;
    T* slab = take_slab();
    for (std::int64_t t = chunk_begin; t < chunk_end; ++t) {
      const std::int32_t begin = s.tile_ranges.data()[2 * t], end = s.tile_ranges.data()[2 * t + 1];
      if (end == begin) continue;
      const TileList<T>& tile = lists.tiles[t];
      grad.Zero(end - begin, C);
      const int x0 = static_cast<int>(t % tiles_x) * kTileSize, y0 = static_cast<int>(t / tiles_x) * kTileSize;
      switch (C) {
        case kFeatureOffset:
          BlendTileBackward<T, kFeatureOffset>(tile, grad, C, x0, y0, width, height, bg, s, og);
          break;
        case kFeatureOffset + 16:
          BlendTileBackward<T, kFeatureOffset + 16>(tile, grad, C, x0, y0, width, height, bg, s, og);
          break;
        default:
          BlendTileBackward<T, 0>(tile, grad, C, x0, y0, width, height, bg, s, og);
      }
      const std::int32_t* ids = s.sorted_ids.data() + begin;
      for (int k = 0; k < end - begin; ++k) {
        if (!grad.touched[k]) continue;
        T* sg = slab + static_cast<std::size_t>(ids[k]) * stride;
        T* sv = sg + kSumValues;
        const T* v_v = grad.v_values.data() + static_cast<std::size_t>(k) * C;
        for (int c = 0; c < C; ++c) sv[c] += v_v[c];
        sg[kSumMean2d] += grad.v_mean2d[k].x;
        sg[kSumMean2d + 1] += grad.v_mean2d[k].y;
        sg[kSumConic] += grad.v_conic[k].a;
        sg[kSumConic + 1] += grad.v_conic[k].b;
        sg[kSumConic + 2] += grad.v_conic[k].c;
        sg[kSumOpacity] += grad.v_opacity[k];
      }
    }
    give_slab(slab);
    Pool<T>().Give(std::move(scratch));
  });
  if (slabs_used == 0) take_slab();  // no tiles: one zero slab
  T* total = (*slabs)[0]->data();
  if (slabs_used > 1) {
    constexpr std::int64_t kReduceGrain = 1 << 14;
    const std::int64_t blocks = (static_cast<std::int64_t>(slab_size) + kReduceGrain - 1) / kReduceGrain;
    core::ParallelFor(blocks, [&](std::int64_t b) {
      const std::size_t lo = static_cast<std::size_t>(b * kReduceGrain);
      const std::size_t hi = std::min(slab_size, lo + kReduceGrain);
      for (int id = 1; id < slabs_used; ++id) {
        const T* __restrict part = (*slabs)[id]->data();
        T* __restrict dst = total;
        for (std::size_t e = lo; e < hi; ++e) dst[e] += part[e];
      }
    });
  }

  // 2. Per Gaussian: through colour (SH), opacity (sigmoid), projection and covariance.
  const CameraView<T> cam = ToCameraView<T>(s.camera);
  const T low_pass = T(s.options.low_pass);
  const BlendGradientSums<T> sums{total, C};
  core::ParallelFor(
      n, [&](std::int64_t i) { BackwardOne(i, cam, g, low_pass, s.radii.data(), s.opacities.data(), sums, out); },
      kGaussianGrain);
  clock.Lap("backward");
}

namespace {

// Blend weights of one tile summed per pixel class: the tile's classes get local slots, each
// pixel adds its contributors' weights alpha * T into sums[k * slots + slot], then the positive
// sums become ClassWeight entries.
void SumTileWeights(const TileList<float>& tile, const std::int32_t* ids, int x0, int y0, int width, int height,
                    const std::int32_t* pixel_class, std::vector<ClassWeight>* out) {
  out->clear();
  const int n = tile.size();
  if (n == 0) return;
  thread_local std::vector<std::int32_t> classes;
  thread_local std::vector<float> sums;
  classes.clear();
  const int x1 = std::min(width, x0 + kTileSize), y1 = std::min(height, y0 + kTileSize);
  int slot_of[kTileSize * kTileSize];
  for (int py = y0; py < y1; ++py)
    for (int px = x0; px < x1; ++px) {
      const std::int32_t c = pixel_class[static_cast<std::size_t>(py) * width + px];
      int slot = -1;
      if (c >= 0) {
        const auto it = std::find(classes.begin(), classes.end(), c);
        slot = static_cast<int>(it - classes.begin());
        if (it == classes.end()) classes.push_back(c);
      }
      slot_of[(py - y0) * kTileSize + (px - x0)] = slot;
    }
  const int m = static_cast<int>(classes.size());
  if (m == 0) return;
  sums.assign(static_cast<std::size_t>(n) * m, 0.f);
  for (int py = y0; py < y1; ++py)
    for (int px = x0; px < x1; ++px) {
      const int slot = slot_of[(py - y0) * kTileSize + (px - x0)];
      if (slot < 0) continue;
      float trans = 1.f;
      bool done = false;
      const float fx = float(px), fy = float(py);
      const int q = ((py - y0) / kSubSize) * kSubPerRow + (px - x0) / kSubSize;
      const int list_end = tile.sub_begin[q + 1];
      for (int base = tile.sub_begin[q]; base < list_end && !done; base += kChunk) {
        const int stop = std::min(list_end, base + kChunk);
        for (std::uint64_t mask = tile.SubPreTest(base, stop, fx, fy); mask != 0; mask &= mask - 1) {
          const int k = tile.sub_ids[base + __builtin_ctzll(mask)];
          float alpha, vis;
          if (!AlphaFromSigma(tile.opacity[k], GaussianSigma(tile.Mean(k), tile.Conic(k), fx, fy), &alpha, &vis))
            continue;
          const float next = trans * (1.f - alpha);
          if (next < kMinTransmittance) {
            done = true;
            break;
          }
          sums[static_cast<std::size_t>(k) * m + slot] += alpha * trans;
          trans = next;
        }
      }
    }
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < m; ++j) {
      const float w = sums[static_cast<std::size_t>(k) * m + j];
      if (w > 0.f) out->push_back({ids[k], classes[j], w});
    }
}

}  // namespace

void SumBlendWeights(const ForwardState& s, const std::int32_t* pixel_class,
                     std::vector<std::vector<ClassWeight>>* per_tile) {
  CCGS_CHECK(s.device.type == core::DeviceType::kCpu,
             "render::SumBlendWeights: the state was filled on " << s.device.ToString()
                                                                 << "; only CPU states are supported");
  CCGS_CHECK(pixel_class != nullptr && per_tile != nullptr, "render::SumBlendWeights: null argument");
  // A blended state keeps every tile's gathered list; without the blend each tile is gathered
  // here, into a list of the thread's own, and dropped (memory of one tile per thread).
  const CpuTileLists<float>* lists = s.options.blend ? &ForwardTileLists(s) : nullptr;
  const int tiles_x = s.camera.tiles_x(), tiles_y = s.camera.tiles_y();
  const int tile_count = tiles_x * tiles_y;
  per_tile->resize(tile_count);
  core::ParallelForRange(tile_count, 1, [&](std::int64_t chunk_begin, std::int64_t chunk_end) {
    thread_local TileList<float> gathered;
    for (std::int64_t t = chunk_begin; t < chunk_end; ++t) {
      const std::int32_t begin = s.tile_ranges.data()[2 * t], end = s.tile_ranges.data()[2 * t + 1];
      const int x0 = static_cast<int>(t % tiles_x) * kTileSize, y0 = static_cast<int>(t / tiles_x) * kTileSize;
      const TileList<float>* tile = lists ? &lists->tiles[t] : &gathered;
      if (!lists) {
        gathered.Gather(s, nullptr, 0, begin, end);
        gathered.BuildSubBlocks(end - begin, x0, y0);
      }
      SumTileWeights(*tile, s.sorted_ids.data() + begin, x0, y0, s.camera.width, s.camera.height, pixel_class,
                     &(*per_tile)[t]);
    }
  });
}

BlendWeightCost AddBlendWeightsCpu(const ForwardState& s, const std::int32_t* pixel_class, const ClassSlots& slots) {
  BlendWeightCost cost;
  core::Timer timer;
  CCGS_CHECK(s.workspace, "render::AddBlendWeights: the state was not filled by render::Forward");
  std::vector<std::vector<ClassWeight>>& tiles = s.workspace->cpu_class_weights;
  SumBlendWeights(s, pixel_class, &tiles);
  cost.sum_seconds = timer.Seconds();
  // Merge in tile order, each thread owning a range of Gaussians: a Gaussian's sums arrive in the
  // same order whatever the thread count.
  const std::int64_t n = s.count;
  const int shards = std::max(1, core::ThreadCount());
  core::ParallelFor(shards, [&](std::int64_t shard) {
    const std::int64_t lo = n * shard / shards, hi = n * (shard + 1) / shards;
    for (const auto& tile : tiles)
      for (const ClassWeight& c : tile) {
        if (c.gaussian < lo || c.gaussian >= hi) continue;
        const std::size_t row = static_cast<std::size_t>(c.gaussian) * slots.slots;
        AddToClassSlots(slots.label + row, slots.weight + row, slots.other + c.gaussian, slots.slots, c.pixel_class,
                        c.weight, PlainSlotOps{});
      }
  });
  cost.merge_seconds = timer.Seconds() - cost.sum_seconds;
  for (const auto& t : tiles) cost.scratch_bytes += t.capacity() * sizeof(ClassWeight);
  return cost;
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

#include "plugins/segmenter_rgbd/rgbd_segmentation.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "framework/algorithms/union_find.h"
#include "framework/core/check.h"
#include "plugins/common/mask_set.h"

namespace ccgs::segmenter_rgbd {

const sdk::OptionSchema<RgbdSegmentationOptions>& RgbdSegmentationSchema() {
  using O = RgbdSegmentationOptions;
  using sdk::AtLeast;
  using sdk::Number;
  static const sdk::OptionSchema<O> schema{
      Number("k", &O::k, sdk::Above(0), "region size scale at 320x240, scaled with the pixel count (larger = larger regions)"),
      Number("colour_weight", &O::colour_weight, AtLeast(0), "weight of the RGB difference"),
      Number("depth_scale", &O::depth_scale, sdk::Above(0), "a depth jump of this fraction of the depth weighs 1"),
      Number("normal_weight", &O::normal_weight, AtLeast(0), "weight of 1 - cos(normal angle)"),
      Number("min_region", &O::min_region, sdk::Range{0, 1, false, true},
             "regions below this fraction of the image are merged into a neighbour"),
      Number("blur", &O::blur, sdk::Between(0, 10), "Gaussian sigma (pixels) on colour before segmenting")};
  return schema;
}

void RgbdSegmentationOptions::Check() const { RgbdSegmentationSchema().Check(*this); }

namespace {

struct Edge {
  float w;
  int a, b;
};

// The region forest of Felzenszwalb-Huttenlocher: union-find plus each region's largest internal
// edge weight.
class Forest {
 public:
  explicit Forest(int n) : sets_(static_cast<std::size_t>(n)), internal_(n, 0.0f) {}
  int Find(int x) const { return sets_.Find(x); }
  // Joins two roots; the larger region's root survives.
  void Join(int a, int b, float w) {
    if (sets_.SetSize(a) < sets_.SetSize(b)) std::swap(a, b);
    sets_.Link(a, b);
    internal_[a] = std::max({internal_[a], internal_[b], w});
  }
  int size(int root) const { return static_cast<int>(sets_.SetSize(root)); }
  float internal(int root) const { return internal_[root]; }

 private:
  algorithms::UnionFind<int> sets_;
  std::vector<float> internal_;
};

// Separable Gaussian blur of an RGB image into floats.
std::vector<float> Blur(const sdk::ImageRgb8& rgb, double sigma) {
  const int w = rgb.width, h = rgb.height;
  std::vector<float> src(rgb.pixels.begin(), rgb.pixels.end());
  if (sigma <= 0) return src;
  const int r = std::max(1, static_cast<int>(std::ceil(2.5 * sigma)));
  std::vector<float> kernel(2 * r + 1);
  float sum = 0;
  for (int i = -r; i <= r; ++i) sum += kernel[i + r] = std::exp(-0.5f * i * i / static_cast<float>(sigma * sigma));
  for (float& k : kernel) k /= sum;
  std::vector<float> tmp(src.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        float acc = 0;
        for (int i = -r; i <= r; ++i) acc += kernel[i + r] * src[(static_cast<std::size_t>(y) * w + std::clamp(x + i, 0, w - 1)) * 3 + c];
        tmp[(static_cast<std::size_t>(y) * w + x) * 3 + c] = acc;
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        float acc = 0;
        for (int i = -r; i <= r; ++i) acc += kernel[i + r] * tmp[(static_cast<std::size_t>(std::clamp(y + i, 0, h - 1)) * w + x) * 3 + c];
        src[(static_cast<std::size_t>(y) * w + x) * 3 + c] = acc;
      }
    }
  }
  return src;
}

}  // namespace

sdk::LabelImage SegmentRgbd(const sdk::Frame& frame, const RgbdSegmentationOptions& options) {
  options.Check();
  const sdk::ImageRgb8& rgb = frame.rgb;
  CCGS_CHECK_INPUT(rgb.channels == 3 && rgb.width > 0 && rgb.height > 0 && rgb.pixels.size() == rgb.pixel_count() * 3,
                   plugins::DescribeFrame(frame) << ": segmenter_rgbd needs an RGB image");
  const int w = rgb.width, h = rgb.height, n = w * h;
  const std::vector<float> colour = Blur(rgb, options.blur);
  // Depth at the colour resolution (nearest) and camera-space points for normals.
  std::vector<float> depth(n, 0.0f);
  const bool has_depth = !frame.depth.empty() && frame.depth.channels == 1;
  if (has_depth) {
    const sdk::DepthImage& d = frame.depth;
    for (int y = 0; y < h; ++y) {
      const int sy = std::min(d.height - 1, static_cast<int>((y + 0.5) * d.height / h));
      for (int x = 0; x < w; ++x) {
        const int sx = std::min(d.width - 1, static_cast<int>((x + 0.5) * d.width / w));
        const float v = d.pixels[static_cast<std::size_t>(sy) * d.width + sx];
        depth[static_cast<std::size_t>(y) * w + x] = std::isfinite(v) && v > 0 ? v : 0.0f;
      }
    }
  }
  std::vector<float> normals(static_cast<std::size_t>(n) * 3, 0.0f);
  const double fx = frame.camera.fx > 0 ? frame.camera.fx : w, fy = frame.camera.fy > 0 ? frame.camera.fy : w;
  const double cx = frame.camera.fx > 0 ? frame.camera.cx : (w - 1) / 2.0, cy = frame.camera.fy > 0 ? frame.camera.cy : (h - 1) / 2.0;
  auto point = [&](int x, int y, float out[3]) {
    const float z = depth[static_cast<std::size_t>(y) * w + x];
    out[0] = static_cast<float>((x - cx) / fx * z);
    out[1] = static_cast<float>((y - cy) / fy * z);
    out[2] = z;
    return z > 0;
  };
  if (has_depth) {
    for (int y = 1; y + 1 < h; ++y) {
      for (int x = 1; x + 1 < w; ++x) {
        float l[3], r[3], u[3], d[3];
        if (!point(x - 1, y, l) || !point(x + 1, y, r) || !point(x, y - 1, u) || !point(x, y + 1, d)) continue;
        const float ax = r[0] - l[0], ay = r[1] - l[1], az = r[2] - l[2];
        const float bx = d[0] - u[0], by = d[1] - u[1], bz = d[2] - u[2];
        float nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
        const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
        if (len <= 0) continue;
        float* o = &normals[(static_cast<std::size_t>(y) * w + x) * 3];
        o[0] = nx / len, o[1] = ny / len, o[2] = nz / len;
      }
    }
  }
  auto weight = [&](int a, int b) {
    const float* ca = &colour[static_cast<std::size_t>(a) * 3];
    const float* cb = &colour[static_cast<std::size_t>(b) * 3];
    const float dc = std::sqrt((ca[0] - cb[0]) * (ca[0] - cb[0]) + (ca[1] - cb[1]) * (ca[1] - cb[1]) + (ca[2] - cb[2]) * (ca[2] - cb[2])) / 255.0f;
    float wgt = static_cast<float>(options.colour_weight) * dc;
    const float da = depth[a], db = depth[b];
    if (da > 0 && db > 0) {
      wgt += std::abs(da - db) / (static_cast<float>(options.depth_scale) * std::min(da, db));
      const float* na = &normals[static_cast<std::size_t>(a) * 3];
      const float* nb = &normals[static_cast<std::size_t>(b) * 3];
      const float dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
      if ((na[0] != 0 || na[1] != 0 || na[2] != 0) && (nb[0] != 0 || nb[1] != 0 || nb[2] != 0)) {
        wgt += static_cast<float>(options.normal_weight) * (1.0f - dot);
      }
    } else if ((da > 0) != (db > 0)) {
      wgt += 1.0f;  // a reading next to a hole: likely an edge
    }
    return wgt;
  };
  std::vector<Edge> edges;
  edges.reserve(static_cast<std::size_t>(n) * 4);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int p = y * w + x;
      if (x + 1 < w) edges.push_back({weight(p, p + 1), p, p + 1});
      if (y + 1 < h) edges.push_back({weight(p, p + w), p, p + w});
      if (x + 1 < w && y + 1 < h) edges.push_back({weight(p, p + w + 1), p, p + w + 1});
      if (x > 0 && y + 1 < h) edges.push_back({weight(p, p + w - 1), p, p + w - 1});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.w < b.w; });
  Forest forest(n);
  // k is given for a 320x240 image; scaled with the pixel count so regions keep their share of it.
  const float k = static_cast<float>(options.k * n / 76800.0);
  for (const Edge& e : edges) {
    int a = forest.Find(e.a), b = forest.Find(e.b);
    if (a == b) continue;
    if (e.w <= std::min(forest.internal(a) + k / forest.size(a), forest.internal(b) + k / forest.size(b))) {
      forest.Join(a, b, e.w);
    }
  }
  const int min_size = static_cast<int>(options.min_region * n);
  for (const Edge& e : edges) {
    int a = forest.Find(e.a), b = forest.Find(e.b);
    if (a != b && (forest.size(a) < min_size || forest.size(b) < min_size)) forest.Join(a, b, e.w);
  }
  sdk::LabelImage labels(w, h, 1, sdk::kNoObject);
  std::vector<sdk::label_t> id_of(n, sdk::kNoObject);
  sdk::label_t next = 1;
  for (int p = 0; p < n; ++p) {
    const int root = forest.Find(p);
    if (id_of[root] == sdk::kNoObject) id_of[root] = next++;
    labels.pixels[p] = id_of[root];
  }
  return labels;
}

}  // namespace ccgs::segmenter_rgbd

#include "framework/synth/raycaster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/RaycastingScene.h>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"

namespace ccgs::synth {
namespace o3c = open3d::core;
using open3d::t::geometry::RaycastingScene;

namespace {
o3c::Tensor Vertices(const SceneObject& o) {
  return o3c::Tensor(o.vertices, {static_cast<int64_t>(o.vertices.size() / 3), 3}, o3c::Float32);
}
o3c::Tensor Triangles(const SceneObject& o) {
  return o3c::Tensor(o.triangles, {static_cast<int64_t>(o.triangles.size() / 3), 3}, o3c::UInt32);
}
}  // namespace

// Ray casting uses a bounding volume hierarchy of our own: the RaycastingScene of the Debian
// Open3D 0.16 build returns no ray hits at all (its point queries work, and serve the distance
// look-ups below).
struct Raycaster::Impl {
  struct Node {
    float lo[3], hi[3];
    std::uint32_t first = 0;  // leaf: first triangle; inner: index of the right child (left is next)
    std::uint32_t count = 0;  // triangles in a leaf, 0 for an inner node
  };
  const Scene& scene;
  RaycastingScene points;  // closest-point queries
  std::vector<sdk::label_t> geometry_to_id;
  std::map<sdk::label_t, std::size_t> id_to_object;
  std::vector<float> tri;              // [T * 9] vertex positions
  std::vector<sdk::label_t> tri_id;    // [T]
  std::vector<Node> nodes;

  explicit Impl(const Scene& s) : scene(s) {}

  void Build() {
    const std::size_t n = tri_id.size();
    std::vector<std::uint32_t> order(n);
    std::vector<float> centre(n * 3);
    for (std::size_t t = 0; t < n; ++t) {
      order[t] = static_cast<std::uint32_t>(t);
      for (int a = 0; a < 3; ++a) centre[t * 3 + a] = (tri[t * 9 + a] + tri[t * 9 + 3 + a] + tri[t * 9 + 6 + a]) / 3;
    }
    nodes.reserve(2 * n);
    BuildNode(order, centre, 0, static_cast<std::uint32_t>(n));
    // Reorder the triangles to leaf order.
    std::vector<float> tri_sorted(tri.size());
    std::vector<sdk::label_t> id_sorted(n);
    for (std::size_t k = 0; k < n; ++k) {
      std::copy_n(&tri[order[k] * 9], 9, &tri_sorted[k * 9]);
      id_sorted[k] = tri_id[order[k]];
    }
    tri.swap(tri_sorted);
    tri_id.swap(id_sorted);
  }

  std::uint32_t BuildNode(std::vector<std::uint32_t>& order, const std::vector<float>& centre, std::uint32_t begin,
                          std::uint32_t end) {
    const std::uint32_t index = static_cast<std::uint32_t>(nodes.size());
    nodes.push_back({});
    Node node;
    for (int a = 0; a < 3; ++a) node.lo[a] = std::numeric_limits<float>::max(), node.hi[a] = -node.lo[a];
    float clo[3], chi[3];
    for (int a = 0; a < 3; ++a) clo[a] = std::numeric_limits<float>::max(), chi[a] = -clo[a];
    for (std::uint32_t k = begin; k < end; ++k) {
      const float* v = &tri[order[k] * 9];
      for (int c = 0; c < 3; ++c) {
        for (int a = 0; a < 3; ++a) node.lo[a] = std::min(node.lo[a], v[c * 3 + a]), node.hi[a] = std::max(node.hi[a], v[c * 3 + a]);
      }
      for (int a = 0; a < 3; ++a) {
        clo[a] = std::min(clo[a], centre[order[k] * 3 + a]);
        chi[a] = std::max(chi[a], centre[order[k] * 3 + a]);
      }
    }
    if (end - begin <= 2) {
      node.first = begin;
      node.count = end - begin;
      nodes[index] = node;
      return index;
    }
    // Binned surface-area heuristic: the room's large wall and floor triangles end up near the root
    // instead of inflating every box below it.
    constexpr int kBins = 12;
    float best_cost = std::numeric_limits<float>::max();
    int best_axis = -1, best_split = 0;
    for (int a = 0; a < 3; ++a) {
      const float extent = chi[a] - clo[a];
      if (extent <= 0) continue;
      struct Bin {
        float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
        float hi[3] = {-std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(), -std::numeric_limits<float>::max()};
        int count = 0;
      } bins[kBins];
      for (std::uint32_t k = begin; k < end; ++k) {
        const int b = std::min(kBins - 1, static_cast<int>((centre[order[k] * 3 + a] - clo[a]) / extent * kBins));
        const float* v = &tri[order[k] * 9];
        ++bins[b].count;
        for (int c = 0; c < 3; ++c) {
          for (int x = 0; x < 3; ++x) {
            bins[b].lo[x] = std::min(bins[b].lo[x], v[c * 3 + x]);
            bins[b].hi[x] = std::max(bins[b].hi[x], v[c * 3 + x]);
          }
        }
      }
      auto area = [](const float* lo, const float* hi) {
        const float d[3] = {std::max(0.f, hi[0] - lo[0]), std::max(0.f, hi[1] - lo[1]), std::max(0.f, hi[2] - lo[2])};
        return d[0] * d[1] + d[1] * d[2] + d[2] * d[0];
      };
      float left_area[kBins], right_area[kBins];
      int left_count[kBins], right_count[kBins];
      Bin acc;
      for (int b = 0; b < kBins; ++b) {
        acc.count += bins[b].count;
        for (int x = 0; x < 3; ++x) acc.lo[x] = std::min(acc.lo[x], bins[b].lo[x]), acc.hi[x] = std::max(acc.hi[x], bins[b].hi[x]);
        left_area[b] = area(acc.lo, acc.hi);
        left_count[b] = acc.count;
      }
      acc = Bin();
      for (int b = kBins - 1; b >= 0; --b) {
        acc.count += bins[b].count;
        for (int x = 0; x < 3; ++x) acc.lo[x] = std::min(acc.lo[x], bins[b].lo[x]), acc.hi[x] = std::max(acc.hi[x], bins[b].hi[x]);
        right_area[b] = area(acc.lo, acc.hi);
        right_count[b] = acc.count;
      }
      for (int b = 0; b + 1 < kBins; ++b) {
        if (left_count[b] == 0 || right_count[b + 1] == 0) continue;
        const float cost = left_area[b] * static_cast<float>(left_count[b]) + right_area[b + 1] * static_cast<float>(right_count[b + 1]);
        if (cost < best_cost) best_cost = cost, best_axis = a, best_split = b;
      }
    }
    std::uint32_t mid = begin + (end - begin) / 2;
    if (best_axis >= 0) {
      const float extent = chi[best_axis] - clo[best_axis];
      const auto it = std::partition(order.begin() + begin, order.begin() + end, [&](std::uint32_t t) {
        return std::min(kBins - 1, static_cast<int>((centre[t * 3 + best_axis] - clo[best_axis]) / extent * kBins)) <= best_split;
      });
      mid = static_cast<std::uint32_t>(it - order.begin());
    }
    if (best_axis < 0 || mid == begin || mid == end) {
      int axis = 0;
      for (int a = 1; a < 3; ++a) {
        if (chi[a] - clo[a] > chi[axis] - clo[axis]) axis = a;
      }
      mid = begin + (end - begin) / 2;
      std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                       [&](std::uint32_t x, std::uint32_t y) { return centre[x * 3 + axis] < centre[y * 3 + axis]; });
    }
    BuildNode(order, centre, begin, mid);
    node.first = BuildNode(order, centre, mid, end);
    node.count = 0;
    nodes[index] = node;
    return index;
  }

  static bool HitBox(const Node& n, const float o[3], const float inv[3], float t_max, float* t_enter) {
    float t0 = 0, t1 = t_max;
    for (int a = 0; a < 3; ++a) {
      float near = (n.lo[a] - o[a]) * inv[a], far = (n.hi[a] - o[a]) * inv[a];
      if (near > far) std::swap(near, far);
      t0 = std::max(t0, near);
      t1 = std::min(t1, far);
    }
    *t_enter = t0;
    return t0 <= t1;
  }

  // Nearest hit along o + t d (t > 0); returns the triangle index or -1.
  std::int64_t Intersect(const float o[3], const float d[3], float* t_hit) const {
    const float inv[3] = {1.0f / d[0], 1.0f / d[1], 1.0f / d[2]};
    float best = std::numeric_limits<float>::infinity();
    std::int64_t best_tri = -1;
    struct Entry {
      std::uint32_t node;
      float t;
    };
    Entry stack[128];
    int top = 0;
    float root_t = 0;
    if (!HitBox(nodes[0], o, inv, best, &root_t)) {
      *t_hit = best;
      return -1;
    }
    stack[top++] = {0, root_t};
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.t > best) continue;
      const Node& n = nodes[e.node];
      if (n.count > 0) {
        for (std::uint32_t k = n.first; k < n.first + n.count; ++k) {
          const float* v = &tri[static_cast<std::size_t>(k) * 9];
          const float e1[3] = {v[3] - v[0], v[4] - v[1], v[5] - v[2]};
          const float e2[3] = {v[6] - v[0], v[7] - v[1], v[8] - v[2]};
          const float p[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
          const float det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
          if (std::abs(det) < 1e-12f) continue;
          const float inv_det = 1.0f / det;
          const float s[3] = {o[0] - v[0], o[1] - v[1], o[2] - v[2]};
          const float u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) * inv_det;
          if (u < 0 || u > 1) continue;
          const float q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
          const float w = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) * inv_det;
          if (w < 0 || u + w > 1) continue;
          const float t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inv_det;
          if (t > 1e-6f && t < best) best = t, best_tri = k;
        }
      } else {
        // Push the farther child first so the nearer one is visited first.
        const std::uint32_t left = e.node + 1, right = n.first;
        float tl = 0, tr = 0;
        const bool hl = HitBox(nodes[left], o, inv, best, &tl), hr = HitBox(nodes[right], o, inv, best, &tr);
        if (hl && hr) {
          if (tl < tr) {
            stack[top++] = {right, tr};
            stack[top++] = {left, tl};
          } else {
            stack[top++] = {left, tl};
            stack[top++] = {right, tr};
          }
        } else if (hl) {
          stack[top++] = {left, tl};
        } else if (hr) {
          stack[top++] = {right, tr};
        }
        CCGS_CHECK(top < 126, "ray caster stack overflow");
      }
    }
    *t_hit = best;
    return best_tri;
  }
};

Raycaster::Raycaster(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {
  CCGS_CHECK(!scene.objects.empty(), "the scene holds no objects");
  for (std::size_t k = 0; k < scene.objects.size(); ++k) {
    const SceneObject& o = scene.objects[k];
    CCGS_CHECK(!o.triangles.empty(), "object " << o.id << " (" << o.class_name << ") has no triangles");
    const std::uint32_t g = impl_->points.AddTriangles(Vertices(o), Triangles(o));
    if (impl_->geometry_to_id.size() <= g) impl_->geometry_to_id.resize(g + 1, sdk::kNoObject);
    impl_->geometry_to_id[g] = o.id;
    impl_->id_to_object[o.id] = k;
    for (std::uint32_t index : o.triangles) {
      CCGS_CHECK(index * 3 + 2 < o.vertices.size(), "object " << o.id << " has a triangle index out of range");
      impl_->tri.insert(impl_->tri.end(), o.vertices.begin() + index * 3, o.vertices.begin() + index * 3 + 3);
    }
    impl_->tri_id.insert(impl_->tri_id.end(), o.triangles.size() / 3, o.id);
  }
  impl_->Build();
}

Raycaster::~Raycaster() = default;

RayHits Raycaster::Cast(const std::vector<float>& rays, int threads) const {
  const std::int64_t n = static_cast<std::int64_t>(rays.size() / 6);
  RayHits hits;
  hits.t.assign(static_cast<std::size_t>(n), std::numeric_limits<float>::infinity());
  hits.id.assign(static_cast<std::size_t>(n), sdk::kNoObject);
  hits.normal.assign(static_cast<std::size_t>(n) * 3, 0.0f);
  auto cast = [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      float t = 0;
      const std::int64_t hit = impl_->Intersect(&rays[k * 6], &rays[k * 6 + 3], &t);
      if (hit < 0) continue;
      hits.t[k] = t;
      hits.id[k] = impl_->tri_id[static_cast<std::size_t>(hit)];
      const float* v = &impl_->tri[static_cast<std::size_t>(hit) * 9];
      const float e1[3] = {v[3] - v[0], v[4] - v[1], v[5] - v[2]}, e2[3] = {v[6] - v[0], v[7] - v[1], v[8] - v[2]};
      float nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      const float len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]) + 1e-30f;
      for (int a = 0; a < 3; ++a) hits.normal[k * 3 + static_cast<std::size_t>(a)] = nrm[a] / len;
    }
  };
  if (threads == 1) {
    cast(0, n);
  } else {
    core::ParallelForRange(n, 4096, cast);
  }
  return hits;
}

RenderedView Raycaster::Render(const sdk::Camera& camera, int threads) const {
  const int w = camera.width, h = camera.height;
  CCGS_CHECK(w > 0 && h > 0 && camera.fx > 0 && camera.fy > 0, "bad camera for rendering");
  const auto& m = camera.cam_to_world;
  std::vector<float> rays(static_cast<std::size_t>(w) * h * 6);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Direction with camera-frame z = 1, so the hit distance is the depth along the optical axis.
      const double dx = (x - camera.cx) / camera.fx, dy = (y - camera.cy) / camera.fy;
      float* r = rays.data() + (static_cast<std::size_t>(y) * w + x) * 6;
      r[0] = static_cast<float>(m[3]);
      r[1] = static_cast<float>(m[7]);
      r[2] = static_cast<float>(m[11]);
      for (int a = 0; a < 3; ++a) r[3 + a] = static_cast<float>(m[a * 4 + 0] * dx + m[a * 4 + 1] * dy + m[a * 4 + 2]);
    }
  }
  const RayHits hits = Cast(rays, threads);
  RenderedView view;
  view.rgb = sdk::ImageRgb8(w, h, 3);
  view.depth = sdk::DepthImage(w, h, 1);
  view.instance = sdk::LabelImage(w, h, 1);
  const auto& light = impl_->scene.light;
  for (std::size_t i = 0; i < hits.id.size(); ++i) {
    if (hits.id[i] == sdk::kNoObject) continue;
    const float* r = rays.data() + i * 6;
    const float t = hits.t[i];
    const float p[3] = {r[0] + t * r[3], r[1] + t * r[4], r[2] + t * r[5]};
    float n[3] = {hits.normal[i * 3], hits.normal[i * 3 + 1], hits.normal[i * 3 + 2]};
    if (n[0] * r[3] + n[1] * r[4] + n[2] * r[5] > 0) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
    float l[3] = {light[0] - p[0], light[1] - p[1], light[2] - p[2]};
    const float ll = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]) + 1e-6f;
    const float diffuse = std::max(0.0f, (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / ll);
    const float fill = std::max(0.0f, 0.35f * n[0] - 0.25f * n[1] + 0.9f * n[2]) * 0.15f;
    const float shade = 0.38f + 0.55f * diffuse + fill;
    const SceneObject& o = impl_->scene.objects[impl_->id_to_object.at(hits.id[i])];
    const std::array<float, 3> c = SurfaceColour(o.material, p);
    for (int a = 0; a < 3; ++a) {
      view.rgb.pixels[i * 3 + static_cast<std::size_t>(a)] =
          static_cast<std::uint8_t>(std::lround(std::clamp(c[static_cast<std::size_t>(a)] * shade, 0.0f, 1.0f) * 255));
    }
    view.depth.pixels[i] = t;
    view.instance.pixels[i] = hits.id[i];
  }
  return view;
}

std::vector<float> Raycaster::DistanceToObject(sdk::label_t id, const std::vector<float>& points) const {
  const auto it = impl_->id_to_object.find(id);
  CCGS_CHECK(it != impl_->id_to_object.end(), "no object with id " << id);
  RaycastingScene single;
  single.AddTriangles(Vertices(impl_->scene.objects[it->second]), Triangles(impl_->scene.objects[it->second]));
  const int64_t n = static_cast<int64_t>(points.size() / 3);
  if (n == 0) return {};
  const o3c::Tensor d = single.ComputeDistance(o3c::Tensor(points, {n, 3}, o3c::Float32)).Contiguous();
  return std::vector<float>(d.GetDataPtr<float>(), d.GetDataPtr<float>() + n);
}

std::vector<float> Raycaster::DistanceToOthers(sdk::label_t id, const std::vector<float>& points) const {
  const int64_t n = static_cast<int64_t>(points.size() / 3);
  if (n == 0) return {};
  RaycastingScene others;
  bool any = false;
  for (const SceneObject& o : impl_->scene.objects) {
    if (o.id == id) continue;
    others.AddTriangles(Vertices(o), Triangles(o));
    any = true;
  }
  if (!any) return std::vector<float>(static_cast<std::size_t>(n), std::numeric_limits<float>::infinity());
  const o3c::Tensor d = others.ComputeDistance(o3c::Tensor(points, {n, 3}, o3c::Float32)).Contiguous();
  return std::vector<float>(d.GetDataPtr<float>(), d.GetDataPtr<float>() + n);
}

std::vector<sdk::label_t> Raycaster::ClosestObject(const std::vector<float>& points) const {
  const int64_t n = static_cast<int64_t>(points.size() / 3);
  if (n == 0) return {};
  auto result = impl_->points.ComputeClosestPoints(o3c::Tensor(points, {n, 3}, o3c::Float32));
  const o3c::Tensor g = result["geometry_ids"].Contiguous();
  std::vector<sdk::label_t> out(static_cast<std::size_t>(n), sdk::kNoObject);
  for (int64_t i = 0; i < n; ++i) {
    const std::uint32_t gid = g.GetDataPtr<std::uint32_t>()[i];
    if (gid < impl_->geometry_to_id.size()) out[static_cast<std::size_t>(i)] = impl_->geometry_to_id[gid];
  }
  return out;
}

}  // namespace ccgs::synth

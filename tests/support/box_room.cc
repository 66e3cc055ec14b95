#include "tests/support/box_room.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "framework/core/parallel_for.h"

namespace ccgs::test_support {
namespace {

using Vec3 = std::array<double, 3>;

Vec3 Sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 Normalized(const Vec3& a) {
  const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return {a[0] / n, a[1] / n, a[2] / n};
}

struct Box {
  Vec3 lo, hi;
  sdk::label_t id;
};

// Slab test; returns the entry distance along the ray (t > 0) or infinity, and the hit axis.
double HitBox(const Box& b, const Vec3& o, const Vec3& d, int* axis) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  int entry_axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (b.lo[k] - o[k]) / d[k], c = (b.hi[k] - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    if (a > t0) t0 = a, entry_axis = k;
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  if (entry_axis < 0) return std::numeric_limits<double>::infinity();
  *axis = entry_axis;
  return t0;
}

}  // namespace

BoxRoom RenderBoxRoom(const BoxRoomOptions& options) {
  constexpr double kHalf = 3.0, kHeight = 2.6;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<Box> boxes;
  // Floor and walls as thin slabs, ids 1..5.
  boxes.push_back({{-kHalf, -kHalf, -0.1}, {kHalf, kHalf, 0.0}, 1});
  boxes.push_back({{-kHalf - 0.1, -kHalf, 0}, {-kHalf, kHalf, kHeight}, 2});
  boxes.push_back({{kHalf, -kHalf, 0}, {kHalf + 0.1, kHalf, kHeight}, 3});
  boxes.push_back({{-kHalf, -kHalf - 0.1, 0}, {kHalf, -kHalf, kHeight}, 4});
  boxes.push_back({{-kHalf, kHalf, 0}, {kHalf, kHalf + 0.1, kHeight}, 5});
  // Boxes on a ring near the walls; every second one touches its predecessor.
  sdk::label_t next_id = 6;
  double angle = u01(rng) * 2 * M_PI;
  for (int i = 0; i < options.boxes; ++i) {
    const double size = 0.35 + 0.4 * u01(rng), tall = 0.3 + 1.0 * u01(rng);
    const bool touch = i % 2 == 1;
    if (!touch) angle += 2 * M_PI / std::max(1, options.boxes) * (1.6 + 0.2 * u01(rng));
    const double r = 2.1;
    Vec3 c = {r * std::cos(angle), r * std::sin(angle), 0};
    if (touch) {  // beside the previous box, sharing a face in x
      const Box& prev = boxes.back();
      const double x = prev.hi[0] + size < kHalf - 0.2 ? prev.hi[0] + size / 2 : prev.lo[0] - size / 2;
      c = {x, 0.5 * (prev.lo[1] + prev.hi[1]), 0};
    }
    boxes.push_back({{c[0] - size / 2, c[1] - size / 2, 0.0}, {c[0] + size / 2, c[1] + size / 2, tall}, next_id++});
  }
  BoxRoom room;
  room.objects = next_id - 1;
  std::vector<std::array<std::uint8_t, 3>> colours(next_id);
  for (auto& col : colours) {
    for (auto& ch : col) ch = static_cast<std::uint8_t>(40 + 200 * u01(rng));
  }
  const int w = options.width, h = options.height;
  const double fx = w / (2.0 * std::tan(M_PI / 6));  // 60 degrees horizontal field of view
  for (int f = 0; f < options.frames; ++f) {
    const double theta = 2 * M_PI * options.laps * f / std::max(1, options.frames);
    const Vec3 eye = {0.4 * std::cos(theta), 0.4 * std::sin(theta), 1.3};
    const Vec3 target = {3 * std::cos(theta + 0.4), 3 * std::sin(theta + 0.4), 0.5};
    const Vec3 fwd = Normalized(Sub(target, eye));
    const Vec3 right = Normalized(Cross(fwd, {0, 0, 1}));
    const Vec3 down = Cross(fwd, right);
    sdk::Frame frame;
    frame.index = f;
    frame.name = "box_room_" + std::to_string(f);
    frame.camera = {w, h, fx, fx, (w - 1) / 2.0, (h - 1) / 2.0, {}};
    frame.camera.cam_to_world = {right[0], down[0], fwd[0], eye[0], right[1], down[1], fwd[1], eye[1],
                                 right[2], down[2], fwd[2], eye[2], 0, 0, 0, 1};
    frame.depth_camera = frame.camera;
    frame.rgb = sdk::ImageRgb8(w, h, 3);
    frame.depth = sdk::DepthImage(w, h, 1);
    sdk::LabelImage ids(w, h, 1);
    core::ParallelFor(h, [&](std::int64_t y) {
      for (int x = 0; x < w; ++x) {
        const double xn = (x - frame.camera.cx) / fx, yn = (y - frame.camera.cy) / fx;
        const Vec3 d = {right[0] * xn + down[0] * yn + fwd[0], right[1] * xn + down[1] * yn + fwd[1],
                        right[2] * xn + down[2] * yn + fwd[2]};
        double best = std::numeric_limits<double>::infinity();
        sdk::label_t id = sdk::kNoObject;
        int axis = 0;
        for (const Box& b : boxes) {
          int a = 0;
          const double t = HitBox(b, eye, d, &a);
          if (t < best) best = t, id = b.id, axis = a;
        }
        const std::size_t p = static_cast<std::size_t>(y) * w + x;
        if (id == sdk::kNoObject) continue;
        frame.depth.pixels[p] = static_cast<float>(best);  // d has unit z in camera axes: t is depth
        ids.pixels[p] = id;
        const double shade = 0.6 + 0.2 * axis;
        for (int c = 0; c < 3; ++c) frame.rgb.pixels[p * 3 + c] = static_cast<std::uint8_t>(std::min(255.0, colours[id][c] * shade));
      }
    }, 4);
    room.frames.push_back(std::move(frame));
    room.instances.push_back(std::move(ids));
  }
  return room;
}

}  // namespace ccgs::test_support

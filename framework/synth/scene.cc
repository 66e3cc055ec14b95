#include "framework/synth/scene.h"

#include <algorithm>
#include <cmath>

namespace ccgs::synth {
namespace {

constexpr float kPi = 3.14159265358979f;

// Deterministic uniform numbers from a seed (mt19937_64's output sequence is specified by the
// standard; distributions are not, so we map the bits ourselves).
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  double Uniform() {  // splitmix64
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  float Range(float lo, float hi) { return lo + static_cast<float>(Uniform()) * (hi - lo); }

 private:
  std::uint64_t state_;
};

struct MeshBuilder {
  std::vector<float>& v;
  std::vector<std::uint32_t>& t;

  std::uint32_t Vertex(float x, float y, float z) {
    v.insert(v.end(), {x, y, z});
    return static_cast<std::uint32_t>(v.size() / 3 - 1);
  }
  void Quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    t.insert(t.end(), {a, b, c, a, c, d});
  }
  // Box centred at (cx, cy, cz) with full sizes (sx, sy, sz), rotated by yaw about z.
  void Box(float cx, float cy, float cz, float sx, float sy, float sz, float yaw = 0) {
    const float c = std::cos(yaw), s = std::sin(yaw);
    std::uint32_t idx[8];
    for (int k = 0; k < 8; ++k) {
      const float dx = (k & 1 ? 0.5f : -0.5f) * sx, dy = (k & 2 ? 0.5f : -0.5f) * sy, dz = (k & 4 ? 0.5f : -0.5f) * sz;
      idx[k] = Vertex(cx + c * dx - s * dy, cy + s * dx + c * dy, cz + dz);
    }
    Quad(idx[0], idx[2], idx[3], idx[1]);  // bottom
    Quad(idx[4], idx[5], idx[7], idx[6]);  // top
    Quad(idx[0], idx[1], idx[5], idx[4]);  // -y
    Quad(idx[2], idx[6], idx[7], idx[3]);  // +y
    Quad(idx[0], idx[4], idx[6], idx[2]);  // -x
    Quad(idx[1], idx[3], idx[7], idx[5]);  // +x
  }
  // Closed cylinder (or truncated cone) standing on z = z0.
  void Cylinder(float cx, float cy, float z0, float r_bottom, float r_top, float h, int segments = 24) {
    const std::uint32_t bottom_centre = Vertex(cx, cy, z0), top_centre = Vertex(cx, cy, z0 + h);
    const std::uint32_t first = static_cast<std::uint32_t>(v.size() / 3);
    for (int k = 0; k < segments; ++k) {
      const float a = 2 * kPi * static_cast<float>(k) / static_cast<float>(segments);
      Vertex(cx + r_bottom * std::cos(a), cy + r_bottom * std::sin(a), z0);
      Vertex(cx + r_top * std::cos(a), cy + r_top * std::sin(a), z0 + h);
    }
    for (int k = 0; k < segments; ++k) {
      const std::uint32_t b0 = first + 2 * static_cast<std::uint32_t>(k), t0 = b0 + 1;
      const std::uint32_t b1 = first + 2 * static_cast<std::uint32_t>((k + 1) % segments), t1 = b1 + 1;
      Quad(b0, b1, t1, t0);
      t.insert(t.end(), {bottom_centre, b1, b0, top_centre, t0, t1});
    }
  }
  void Sphere(float cx, float cy, float cz, float r, int rings = 12, int segments = 24) {
    const std::uint32_t first = static_cast<std::uint32_t>(v.size() / 3);
    for (int i = 0; i <= rings; ++i) {
      const float phi = kPi * static_cast<float>(i) / static_cast<float>(rings);
      for (int k = 0; k < segments; ++k) {
        const float a = 2 * kPi * static_cast<float>(k) / static_cast<float>(segments);
        Vertex(cx + r * std::sin(phi) * std::cos(a), cy + r * std::sin(phi) * std::sin(a), cz + r * std::cos(phi));
      }
    }
    for (int i = 0; i < rings; ++i) {
      for (int k = 0; k < segments; ++k) {
        const auto at = [&](int ii, int kk) {
          return first + static_cast<std::uint32_t>(ii * segments + (kk % segments));
        };
        Quad(at(i, k), at(i + 1, k), at(i + 1, k + 1), at(i, k + 1));
      }
    }
  }
  // A flat rectangle given by a corner and two edge vectors.
  void Rect(const std::array<float, 3>& o, const std::array<float, 3>& e1, const std::array<float, 3>& e2) {
    const std::uint32_t a = Vertex(o[0], o[1], o[2]);
    const std::uint32_t b = Vertex(o[0] + e1[0], o[1] + e1[1], o[2] + e1[2]);
    const std::uint32_t c = Vertex(o[0] + e1[0] + e2[0], o[1] + e1[1] + e2[1], o[2] + e1[2] + e2[2]);
    const std::uint32_t d = Vertex(o[0] + e2[0], o[1] + e2[1], o[2] + e2[2]);
    Quad(a, b, c, d);
  }
};

float Hash3(int x, int y, int z, std::uint32_t seed) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 73856093u ^ static_cast<std::uint32_t>(y) * 19349663u ^
                    static_cast<std::uint32_t>(z) * 83492791u ^ seed * 2654435761u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return static_cast<float>(h & 0xFFFFFF) / static_cast<float>(0xFFFFFF);
}

// Trilinear value noise in [0, 1].
float ValueNoise(float x, float y, float z, std::uint32_t seed) {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
  float tx = x - fx, ty = y - fy, tz = z - fz;
  tx = tx * tx * (3 - 2 * tx), ty = ty * ty * (3 - 2 * ty), tz = tz * tz * (3 - 2 * tz);
  float result = 0;
  for (int k = 0; k < 8; ++k) {
    const int dx = k & 1, dy = (k >> 1) & 1, dz = (k >> 2) & 1;
    const float w = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty) * (dz ? tz : 1 - tz);
    result += w * Hash3(ix + dx, iy + dy, iz + dz, seed);
  }
  return result;
}

Material MakeMaterial(Material::Pattern pattern, std::array<float, 3> base, std::array<float, 3> accent, float scale,
                      Random& random) {
  Material m;
  m.pattern = pattern;
  for (int c = 0; c < 3; ++c) {
    m.base[static_cast<std::size_t>(c)] = std::clamp(base[static_cast<std::size_t>(c)] + random.Range(-0.04f, 0.04f), 0.f, 1.f);
    m.accent[static_cast<std::size_t>(c)] = std::clamp(accent[static_cast<std::size_t>(c)] + random.Range(-0.04f, 0.04f), 0.f, 1.f);
  }
  m.scale = scale;
  m.seed = static_cast<std::uint32_t>(random.Uniform() * 4294967295.0);
  return m;
}

}  // namespace

std::array<float, 3> SurfaceColour(const Material& m, const float p[3]) {
  float mix = 0;  // 0 = base, 1 = accent
  const float s = std::max(m.scale, 1e-3f);
  switch (m.pattern) {
    case Material::Pattern::kPlain: break;
    case Material::Pattern::kChecker: {
      const int k = static_cast<int>(std::floor(p[0] / s + 1e-4f)) + static_cast<int>(std::floor(p[1] / s + 1e-4f)) +
                    static_cast<int>(std::floor(p[2] / s + 1e-4f));
      mix = (k & 1) ? 1.0f : 0.0f;
      break;
    }
    case Material::Pattern::kStripes: mix = 0.5f + 0.5f * std::sin(2 * kPi * (p[0] + p[1] + 0.5f * p[2]) / s); break;
    case Material::Pattern::kNoise:
      mix = 0.65f * ValueNoise(p[0] / s, p[1] / s, p[2] / s, m.seed) +
            0.35f * ValueNoise(3 * p[0] / s, 3 * p[1] / s, 3 * p[2] / s, m.seed + 1);
      break;
    case Material::Pattern::kWood: {
      const float warp = 0.6f * ValueNoise(p[0] / s, p[1] / s, p[2] * 4 / s, m.seed);
      const float r = std::sqrt(p[0] * p[0] + p[2] * p[2]) / (0.15f * s) + warp * 4;
      mix = 0.5f + 0.5f * std::sin(r * 2 * kPi * 0.25f);
      break;
    }
    case Material::Pattern::kDots: {
      const float gx = p[0] / s - std::floor(p[0] / s) - 0.5f, gy = p[1] / s - std::floor(p[1] / s) - 0.5f,
                  gz = p[2] / s - std::floor(p[2] / s) - 0.5f;
      mix = (gx * gx + gy * gy + gz * gz) < 0.09f ? 1.0f : 0.0f;
      break;
    }
  }
  const float fine = m.noise * (ValueNoise(p[0] * 40, p[1] * 40, p[2] * 40, m.seed + 7) - 0.5f) * 2;
  std::array<float, 3> c;
  for (std::size_t k = 0; k < 3; ++k) c[k] = std::clamp(m.base[k] * (1 - mix) + m.accent[k] * mix + fine, 0.0f, 1.0f);
  return c;
}

void Scene::UpdateBounds() {
  bool first = true;
  for (const SceneObject& o : objects) {
    for (std::size_t i = 0; i + 2 < o.vertices.size(); i += 3) {
      for (std::size_t a = 0; a < 3; ++a) {
        const float v = o.vertices[i + a];
        bounds_min[a] = first ? v : std::min(bounds_min[a], v);
        bounds_max[a] = first ? v : std::max(bounds_max[a], v);
      }
      first = false;
    }
  }
}

Scene BuildRoomScene(std::uint64_t seed) {
  Random random(seed);
  Scene scene;
  constexpr float kX = 3.0f, kY = 2.5f, kZ = 2.8f;  // half-extents in x, y; height
  using P = Material::Pattern;
  auto add = [&](const std::string& class_name, Material material, bool structure) -> MeshBuilder {
    SceneObject o;
    o.id = static_cast<sdk::label_t>(scene.objects.size() + 1);
    o.class_name = class_name;
    o.material = material;
    o.structure = structure;
    scene.objects.push_back(std::move(o));
    return MeshBuilder{scene.objects.back().vertices, scene.objects.back().triangles};
  };
  // Structure: one inward-facing rectangle each. Objects keep 1 mm off every other surface (a
  // touching pair is 1 mm apart) so no two objects share a face: ground-truth sampling can then
  // tell which faces are hidden by a neighbour.
  add("floor", MakeMaterial(P::kWood, {0.55f, 0.38f, 0.22f}, {0.38f, 0.24f, 0.12f}, 0.5f, random), true)
      .Rect({-kX, -kY, 0}, {2 * kX, 0, 0}, {0, 2 * kY, 0});
  add("ceiling", MakeMaterial(P::kNoise, {0.92f, 0.92f, 0.90f}, {0.80f, 0.80f, 0.78f}, 0.6f, random), true)
      .Rect({-kX, -kY, kZ}, {0, 2 * kY, 0}, {2 * kX, 0, 0});
  const std::array<float, 3> wall_colours[4] = {
      {0.80f, 0.76f, 0.66f}, {0.66f, 0.74f, 0.80f}, {0.78f, 0.70f, 0.72f}, {0.70f, 0.78f, 0.68f}};
  add("wall", MakeMaterial(P::kStripes, wall_colours[0], {0.72f, 0.66f, 0.56f}, 0.35f, random), true)
      .Rect({-kX, kY, 0}, {2 * kX, 0, 0}, {0, 0, kZ});  // +y wall
  add("wall", MakeMaterial(P::kNoise, wall_colours[1], {0.52f, 0.60f, 0.70f}, 0.3f, random), true)
      .Rect({-kX, -kY, 0}, {0, 0, kZ}, {2 * kX, 0, 0});  // -y wall
  add("wall", MakeMaterial(P::kChecker, wall_colours[2], {0.66f, 0.58f, 0.62f}, 0.4f, random), true)
      .Rect({kX, -kY, 0}, {0, 2 * kY, 0}, {0, 0, kZ});  // +x wall
  add("wall", MakeMaterial(P::kNoise, wall_colours[3], {0.56f, 0.66f, 0.52f}, 0.25f, random), true)
      .Rect({-kX, -kY, 0}, {0, 0, kZ}, {0, 2 * kY, 0});  // -x wall

  // Table group: table, mug on it, two identical chairs side by side in front of it.
  const float tx = 1.1f + random.Range(-0.15f, 0.15f), ty = 0.6f + random.Range(-0.15f, 0.15f);
  {
    MeshBuilder m = add("table", MakeMaterial(P::kWood, {0.62f, 0.45f, 0.28f}, {0.45f, 0.30f, 0.16f}, 0.3f, random), false);
    m.Box(tx, ty, 0.72f, 1.2f, 0.8f, 0.04f);
    for (int k = 0; k < 4; ++k) m.Box(tx + (k & 1 ? 0.54f : -0.54f), ty + (k & 2 ? 0.34f : -0.34f), 0.351f, 0.05f, 0.05f, 0.70f);
  }
  add("mug", MakeMaterial(P::kStripes, {0.85f, 0.15f, 0.12f}, {0.95f, 0.90f, 0.85f}, 0.03f, random), false)
      .Cylinder(tx + 0.3f, ty + 0.15f, 0.741f, 0.04f, 0.045f, 0.10f);
  const Material chair = MakeMaterial(P::kChecker, {0.20f, 0.35f, 0.60f}, {0.12f, 0.22f, 0.42f}, 0.08f, random);
  for (int side = 0; side < 2; ++side) {
    MeshBuilder m = add("chair", chair, false);  // same geometry and material: truly identical
    const float cx = tx - 0.27f + 0.54f * static_cast<float>(side), cy = ty - 0.75f;
    m.Box(cx, cy, 0.45f, 0.44f, 0.44f, 0.04f);
    m.Box(cx, cy - 0.20f, 0.70f, 0.44f, 0.04f, 0.46f);
    for (int k = 0; k < 4; ++k) m.Box(cx + (k & 1 ? 0.19f : -0.19f), cy + (k & 2 ? 0.19f : -0.19f), 0.216f, 0.035f, 0.035f, 0.43f);
  }
  // Thin floor lamp in a corner.
  {
    MeshBuilder m = add("lamp", MakeMaterial(P::kPlain, {0.15f, 0.15f, 0.16f}, {0.3f, 0.3f, 0.3f}, 0.1f, random), false);
    const float lx = -2.45f + random.Range(-0.05f, 0.05f), ly = 1.95f;
    m.Cylinder(lx, ly, 0.001f, 0.16f, 0.16f, 0.02f);
    m.Cylinder(lx, ly, 0.02f, 0.012f, 0.012f, 1.45f, 12);
    m.Cylinder(lx, ly, 1.47f, 0.20f, 0.12f, 0.22f);
  }
  add("poster", MakeMaterial(P::kDots, {0.95f, 0.85f, 0.30f}, {0.20f, 0.45f, 0.25f}, 0.12f, random), false)
      .Box(-0.4f + random.Range(-0.2f, 0.2f), kY - 0.007f, 1.55f, 0.9f, 0.012f, 0.65f);
  // Cabinet against the -x wall with a crate touching its side.
  const float cab_y = -1.1f + random.Range(-0.1f, 0.1f);
  add("cabinet", MakeMaterial(P::kWood, {0.42f, 0.30f, 0.22f}, {0.30f, 0.20f, 0.14f}, 0.25f, random), false)
      .Box(-kX + 0.251f, cab_y, 0.451f, 0.5f, 0.8f, 0.9f);
  add("crate", MakeMaterial(P::kChecker, {0.75f, 0.62f, 0.35f}, {0.60f, 0.48f, 0.25f}, 0.1f, random), false)
      .Box(-kX + 0.251f, cab_y + 0.4f + 0.251f, 0.251f, 0.45f, 0.5f, 0.5f);
  {
    MeshBuilder m = add("sofa", MakeMaterial(P::kNoise, {0.35f, 0.55f, 0.35f}, {0.22f, 0.40f, 0.25f}, 0.12f, random), false);
    const float sx = -0.3f + random.Range(-0.2f, 0.2f), sy = -kY + 0.45f;
    m.Box(sx, sy, 0.211f, 2.0f, 0.85f, 0.42f);
    m.Box(sx, sy - 0.33f, 0.63f, 2.0f, 0.2f, 0.42f);
    m.Box(sx - 0.92f, sy + 0.05f, 0.55f, 0.16f, 0.75f, 0.26f);
    m.Box(sx + 0.92f, sy + 0.05f, 0.55f, 0.16f, 0.75f, 0.26f);
  }
  {
    MeshBuilder m = add("bookshelf", MakeMaterial(P::kStripes, {0.55f, 0.25f, 0.20f}, {0.25f, 0.30f, 0.55f}, 0.07f, random), false);
    const float by = -1.3f + random.Range(-0.1f, 0.1f);
    m.Box(kX - 0.181f, by, 0.901f, 0.36f, 1.0f, 1.8f);
  }
  add("ball", MakeMaterial(P::kChecker, {0.95f, 0.95f, 0.95f}, {0.10f, 0.10f, 0.10f}, 0.07f, random), false)
      .Sphere(0.1f + random.Range(-0.2f, 0.2f), 1.5f, 0.121f, 0.12f);
  {
    MeshBuilder m = add("plant", MakeMaterial(P::kNoise, {0.20f, 0.50f, 0.18f}, {0.45f, 0.30f, 0.18f}, 0.05f, random), false);
    const float px = 2.45f, py = 1.95f + random.Range(-0.05f, 0.05f);
    m.Cylinder(px, py, 0.001f, 0.13f, 0.17f, 0.32f);
    m.Sphere(px, py, 0.62f, 0.30f);
  }
  add("bin", MakeMaterial(P::kStripes, {0.30f, 0.30f, 0.34f}, {0.55f, 0.55f, 0.60f}, 0.05f, random), false)
      .Cylinder(-1.6f + random.Range(-0.1f, 0.1f), 2.15f, 0.001f, 0.13f, 0.15f, 0.38f);
  add("rug", MakeMaterial(P::kChecker, {0.70f, 0.25f, 0.30f}, {0.85f, 0.75f, 0.55f}, 0.25f, random), false)
      .Box(-0.6f + random.Range(-0.1f, 0.1f), 0.2f, 0.005f, 1.6f, 1.2f, 0.008f);
  scene.light = {0.2f, 0.1f, kZ - 0.2f};
  scene.camera_inside = true;
  scene.UpdateBounds();
  return scene;
}

}  // namespace ccgs::synth

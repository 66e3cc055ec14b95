#include "framework/synth/generate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/io/dataset.h"
#include "framework/io/image_io.h"
#include "framework/io/ply.h"
#include "framework/synth/raycaster.h"

namespace ccgs::synth {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
Vec3 Cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double Dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 Normalised(Vec3 a) {
  const double n = std::sqrt(Dot(a, a));
  return n > 0 ? (1.0 / n) * a : a;
}

// Camera looking along `forward` from `position`, z up, OpenCV axes (x right, y down, z forward).
std::array<double, 16> LookAlong(Vec3 position, Vec3 forward) {
  const Vec3 f = Normalised(forward);
  const Vec3 r = Normalised(Cross(f, {0, 0, 1}));
  const Vec3 d = Cross(f, r);
  return {r.x, d.x, f.x, position.x, r.y, d.y, f.y, position.y, r.z, d.z, f.z, position.z, 0, 0, 0, 1};
}

std::uint64_t Mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}
double Unit(std::uint64_t seed, std::uint64_t k) { return static_cast<double>(Mix(seed * 0x9E3779B97F4A7C15ull + k) >> 11) * 0x1.0p-53; }

}  // namespace

void GenerateOptions::Check() const {
  CCGS_CHECK_INPUT(frames >= 1 && frames <= 100000, "generate: frames must be in 1..100000, got " << frames);
  CCGS_CHECK_INPUT(width >= 8 && height >= 8 && width <= 8192 && height <= 8192,
                   "generate: size " << width << "x" << height << " must be between 8x8 and 8192x8192");
  CCGS_CHECK_INPUT(preset == "room" || preset == "hard", "generate: preset must be 'room' or 'hard', got '" << preset << "'");
  CCGS_CHECK_INPUT(laps > 0 && laps <= 100, "generate: laps must be in (0, 100], got " << laps);
  CCGS_CHECK_INPUT(gt_point_density >= 0 && gt_point_density <= 1e6,
                   "generate: gt_point_density must be in [0, 1e6] points per square metre, got " << gt_point_density);
}

sdk::Camera GeneratedCamera(const GenerateOptions& options, const Scene& scene, int i) {
  sdk::Camera camera;
  camera.width = options.width;
  camera.height = options.height;
  // The Replica (Semantic-NeRF) convention: 90 degree horizontal field of view.
  camera.fx = camera.fy = options.width / 2.0;
  camera.cx = (options.width - 1) / 2.0;
  camera.cy = (options.height - 1) / 2.0;
  const bool hard = options.preset == "hard";
  const double phase = 2 * kPi * Unit(options.seed, 1);
  // Path parameter in [0, 1): in order for "room"; for "hard" a golden-ratio walk over the same path,
  // so consecutive frames are about half a lap apart.
  const double u = hard ? std::fmod(Unit(options.seed, 2) + 0.381966011250105 * i, 1.0)
                        : static_cast<double>(i) / options.frames;
  const double theta = phase + 2 * kPi * options.laps * u;
  const Vec3 lo{scene.bounds_min[0], scene.bounds_min[1], scene.bounds_min[2]};
  const Vec3 hi{scene.bounds_max[0], scene.bounds_max[1], scene.bounds_max[2]};
  const Vec3 centre = 0.5 * (lo + hi), extent = hi - lo;
  const double wobble = hard ? 2.0 : 1.0;
  if (scene.camera_inside) {
    // An ellipse inside the room, looking ahead and a little inwards, tilted down:
    // each object is seen for a stretch of the lap, leaves the view, and comes back a lap later.
    const Vec3 position{centre.x + 0.42 * 0.5 * extent.x * std::cos(theta),
                        centre.y + 0.42 * 0.5 * extent.y * std::sin(theta),
                        lo.z + std::min(1.45, 0.55 * extent.z) + wobble * 0.10 * std::sin(3 * theta)};
    const double yaw = theta + 0.62 * kPi;
    const double pitch = -0.42 + wobble * 0.10 * std::sin(2 * theta + 0.5);
    camera.cam_to_world = LookAlong(position, {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)});
  } else {
    // An orbit outside the scene, looking at a target that drifts around its centre.
    const double radius = 0.75 * std::sqrt(extent.x * extent.x + extent.y * extent.y) + 0.2;
    const Vec3 position{centre.x + radius * std::cos(theta), centre.y + radius * std::sin(theta),
                        centre.z + (0.35 + wobble * 0.1 * std::sin(2 * theta)) * extent.z + 0.1 * radius};
    const Vec3 target{centre.x + 0.2 * extent.x * std::cos(2 * theta), centre.y + 0.2 * extent.y * std::sin(3 * theta),
                      centre.z};
    camera.cam_to_world = LookAlong(position, target - position);
  }
  return camera;
}

namespace {

// Points sampled uniformly by area on every object's surface, without the faces that lie against
// another object (within 2.5 mm: a box's bottom on the floor, a poster's back on its wall), which
// no camera can see.
sdk::SegmentedPointCloud SampleGroundTruth(const Scene& scene, const Raycaster& raycaster, double density,
                                           std::uint64_t seed) {
  sdk::SegmentedPointCloud cloud;
  std::uint64_t counter = 0;
  for (const SceneObject& o : scene.objects) {
    std::vector<float> points;
    for (std::size_t t = 0; t + 2 < o.triangles.size(); t += 3) {
      const float* a = &o.vertices[o.triangles[t] * 3];
      const float* b = &o.vertices[o.triangles[t + 1] * 3];
      const float* c = &o.vertices[o.triangles[t + 2] * 3];
      const Vec3 A{a[0], a[1], a[2]}, B{b[0], b[1], b[2]}, C{c[0], c[1], c[2]};
      const Vec3 cr = Cross(B - A, C - A);
      const double expected = 0.5 * std::sqrt(Dot(cr, cr)) * density;
      int count = static_cast<int>(expected);
      if (Unit(seed, ++counter) < expected - count) ++count;
      for (int k = 0; k < count; ++k) {
        double r1 = Unit(seed, ++counter), r2 = Unit(seed, ++counter);
        if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
        const Vec3 p = A + r1 * (B - A) + r2 * (C - A);
        points.insert(points.end(), {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)});
      }
    }
    const std::vector<float> others = raycaster.DistanceToOthers(o.id, points);
    for (std::size_t i = 0; i < others.size(); ++i) {
      if (others[i] < 0.0025f) continue;
      const float* p = &points[i * 3];
      const std::array<float, 3> c = SurfaceColour(o.material, p);
      cloud.xyz.insert(cloud.xyz.end(), p, p + 3);
      for (float v : c) cloud.rgb.push_back(static_cast<std::uint8_t>(std::lround(v * 255)));
      cloud.labels.push_back(o.id);
    }
  }
  return cloud;
}

void WriteSceneMesh(const fs::path& path, const Scene& scene) {
  std::size_t vertices = 0, triangles = 0;
  for (const SceneObject& o : scene.objects) vertices += o.vertices.size() / 3, triangles += o.triangles.size() / 3;
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> red, green, blue;
  std::vector<std::int32_t> label, faces;
  x.reserve(vertices), y.reserve(vertices), z.reserve(vertices), faces.reserve(triangles * 3);
  for (const SceneObject& o : scene.objects) {
    const std::int32_t base = static_cast<std::int32_t>(x.size());
    for (std::size_t i = 0; i + 2 < o.vertices.size(); i += 3) {
      x.push_back(o.vertices[i]), y.push_back(o.vertices[i + 1]), z.push_back(o.vertices[i + 2]);
      red.push_back(static_cast<std::uint8_t>(std::lround(o.material.base[0] * 255)));
      green.push_back(static_cast<std::uint8_t>(std::lround(o.material.base[1] * 255)));
      blue.push_back(static_cast<std::uint8_t>(std::lround(o.material.base[2] * 255)));
      label.push_back(o.id);
    }
    for (std::uint32_t t : o.triangles) faces.push_back(base + static_cast<std::int32_t>(t));
  }
  io::PlyElement vertex("vertex", vertices);
  vertex.Add("x", std::move(x)).Add("y", std::move(y)).Add("z", std::move(z));
  vertex.Add("red", std::move(red)).Add("green", std::move(green)).Add("blue", std::move(blue));
  vertex.Add("label", std::move(label));
  io::PlyElement face("face", triangles);
  face.AddList("vertex_indices", std::move(faces), 3);
  io::PlyData ply;
  ply.comments.push_back("scene mesh, z up, metres; label = object id (gt_objects.json)");
  ply.elements.push_back(std::move(vertex));
  ply.elements.push_back(std::move(face));
  io::WritePly(path, ply);
}

}  // namespace

GenerateSummary GenerateRoom(const GenerateOptions& options, const std::string& out_dir,
                             const sdk::ProgressCallback& progress) {
  options.Check();
  core::Timer timer;
  const Scene scene = options.mesh_path.empty() ? BuildRoomScene(options.seed)
                                                : LoadMeshScene(options.mesh_path, options.seed, options.mesh_y_up);
  const Raycaster raycaster(scene);
  const fs::path out(out_dir);
  for (const char* sub : {"", "rgb", "depth", "semantic_instance", "semantic_class"}) {
    core::EnsureWritableDirectory(out / sub);
  }
  // Frames of an earlier, longer run in the same folder would pair with the wrong poses.
  for (const auto& [sub, prefix] : std::vector<std::pair<std::string, std::string>>{
           {"rgb", "rgb_"}, {"depth", "depth_"}, {"semantic_instance", "semantic_instance_"}, {"semantic_class", "semantic_class_"}}) {
    for (const auto& entry : fs::directory_iterator(out / sub)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind(prefix, 0) != 0 || entry.path().extension() != ".png") continue;
      const std::string middle = name.substr(prefix.size(), name.size() - prefix.size() - 4);
      if (!middle.empty() && std::all_of(middle.begin(), middle.end(), ::isdigit) && std::stoll(middle) >= options.frames) {
        fs::remove(entry.path());
      }
    }
  }
  // Class ids in order of first appearance.
  std::map<std::string, int> class_ids;
  std::vector<int> object_class(scene.objects.size() + 1, 0);
  for (const SceneObject& o : scene.objects) {
    auto it = class_ids.emplace(o.class_name, static_cast<int>(class_ids.size()) + 1).first;
    object_class[static_cast<std::size_t>(o.id)] = it->second;
  }

  std::vector<sdk::Camera> cameras(static_cast<std::size_t>(options.frames));
  for (int i = 0; i < options.frames; ++i) cameras[static_cast<std::size_t>(i)] = GeneratedCamera(options, scene, i);
  std::mutex progress_mutex;
  std::int64_t done = 0;
  bool stop = false;
  core::ParallelFor(options.frames, [&](std::int64_t i) {
    {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (stop) return;
    }
    const RenderedView view = raycaster.Render(cameras[static_cast<std::size_t>(i)], 1);
    sdk::LabelImage classes(view.instance.width, view.instance.height, 1);
    for (std::size_t p = 0; p < classes.pixels.size(); ++p) {
      classes.pixels[p] = object_class[static_cast<std::size_t>(view.instance.pixels[p])];
    }
    const std::string n = std::to_string(i);
    io::WriteImagePng(out / "rgb" / ("rgb_" + n + ".png"), view.rgb);
    io::WriteDepthPng(out / "depth" / ("depth_" + n + ".png"), view.depth);
    io::WriteLabelPng(out / "semantic_instance" / ("semantic_instance_" + n + ".png"), view.instance);
    io::WriteLabelPng(out / "semantic_class" / ("semantic_class_" + n + ".png"), classes);
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (!sdk::ReportProgress(progress, {"generate", done, options.frames, {}})) stop = true;
  });
  CCGS_CHECK(!stop, "generation stopped before all frames were written");

  core::WriteStreamAtomically(out / "traj_w_c.txt", [&](std::ostream& s) {
    char line[512];
    for (const sdk::Camera& c : cameras) {
      const auto& m = c.cam_to_world;
      std::snprintf(line, sizeof(line), "%.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                    m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], m[12], m[13], m[14], m[15]);
      s << line;
    }
  }, false);

  const sdk::SegmentedPointCloud cloud = SampleGroundTruth(scene, raycaster, options.gt_point_density, options.seed);
  io::WriteSegmentedPointCloudPly(out / "gt_point_cloud.ply", cloud);
  if (options.write_mesh) WriteSceneMesh(out / "gt_mesh.ply", scene);
  std::vector<io::ObjectInfo> objects;
  for (const SceneObject& o : scene.objects) {
    io::ObjectInfo info;
    info.id = o.id;
    info.class_name = o.class_name;
    for (int c = 0; c < 3; ++c) {
      info.colour[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(std::lround(o.material.base[static_cast<std::size_t>(c)] * 255));
    }
    objects.push_back(info);
  }
  io::WriteObjectsJson((out / "gt_objects.json").string(), objects);

  GenerateSummary summary;
  summary.frames = options.frames;
  summary.objects = static_cast<int>(scene.objects.size());
  summary.gt_points = static_cast<std::int64_t>(cloud.size());
  summary.out_dir = out.string();
  summary.seconds = timer.Seconds();
  return summary;
}

}  // namespace ccgs::synth

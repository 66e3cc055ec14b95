// bench_mesh: the per-object meshes of a field against its dataset's 3D ground truth. Meshes every
// object (exporters/mesh ReconstructObjectMesh, the mesh export's reconstruction) and reports, per
// object: the kind of surface (plane patch or closed), its triangles, how far the mesh's box reaches
// beyond the object's Gaussians' box, and the Chamfer distance between points sampled on the mesh
// (area-weighted, fixed seed) and the ground-truth points of the object it is matched to
// (mIoU_3D's one-to-one matching); then the total reconstruction time.
//   bench_mesh --field FIELD.ply --dataset DIR [--clean] [--samples 20000] [--json]
// --clean first applies the per-object cleaning of scene/object_cleaning.h (as the run's final pass).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "exporters/mesh/mesh_exporter.h"
#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "framework/eval/field_metrics.h"
#include "framework/io/dataset.h"
#include "framework/scene/field_ply.h"
#include "framework/scene/scene_graph.h"

namespace {
using namespace ccgs;

// Points on the mesh's triangles, about `count` in all, each triangle getting its share of the area.
std::vector<float> SampleSurface(const exporters::TriangleMesh& mesh, std::size_t count) {
  const std::size_t t = mesh.triangles.size() / 3;
  std::vector<double> area(t);
  double total = 0;
  const auto v = [&](std::uint32_t k, int a) { return double(mesh.vertices[k * 3 + a]); };
  for (std::size_t f = 0; f < t; ++f) {
    const std::uint32_t a = mesh.triangles[f * 3], b = mesh.triangles[f * 3 + 1], c = mesh.triangles[f * 3 + 2];
    double e1[3], e2[3];
    for (int x = 0; x < 3; ++x) e1[x] = v(b, x) - v(a, x), e2[x] = v(c, x) - v(a, x);
    const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
    area[f] = 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
    total += area[f];
  }
  std::vector<float> out;
  if (!(total > 0)) {
    out = mesh.vertices;
    return out;
  }
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t f = 0; f < t; ++f) {
    const double want = area[f] / total * static_cast<double>(count);
    std::size_t n = static_cast<std::size_t>(want);
    if (u(rng) < want - static_cast<double>(n)) ++n;
    const std::uint32_t a = mesh.triangles[f * 3], b = mesh.triangles[f * 3 + 1], c = mesh.triangles[f * 3 + 2];
    for (std::size_t s = 0; s < n; ++s) {
      double r1 = u(rng), r2 = u(rng);
      if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
      for (int x = 0; x < 3; ++x) out.push_back(static_cast<float>(v(a, x) + r1 * (v(b, x) - v(a, x)) + r2 * (v(c, x) - v(a, x))));
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_mesh: per-object meshes against a dataset's 3D ground truth");
  std::string field_path, dataset_path;
  bool clean = false, json = false;
  std::size_t samples = 20000;
  app.add_option("--field", field_path, "Field file")->required();
  app.add_option("--dataset", dataset_path, "Dataset with a labelled ground-truth point cloud (ccgs generate's room)")->required();
  app.add_flag("--clean", clean, "Clean the objects first (the run's final pass)");
  app.add_option("--samples", samples, "Points sampled on each mesh for the Chamfer distance")->capture_default_str();
  app.add_flag("--json", json, "Print the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    scene::FieldMetadata metadata;
    scene::SceneGraph graph(scene::ReadFieldPly(field_path, &metadata), metadata.class_names);
    scene::ApplyMetadata(graph, metadata);
    if (clean) graph.CleanObjects();
    io::DatasetOptions dataset_options;
    dataset_options.path = dataset_path;
    const auto dataset = io::OpenDataset(dataset_options);
    CCGS_CHECK_INPUT(dataset->HasPointCloud(), dataset_path << ": no labelled ground-truth point cloud");
    const sdk::SegmentedPointCloud gt = dataset->LoadPointCloud();
    std::map<sdk::label_t, std::string> gt_class;
    if (dataset->HasObjects()) {
      for (const auto& o : dataset->LoadObjects()) gt_class[o.id] = o.class_name;
    }
    eval::Miou3dOptions miou_options;
    miou_options.gamma = 0.05;
    const auto matching = eval::Miou3d(graph.field().means, graph.field().labels, gt.xyz, gt.labels, miou_options).matched;
    std::map<sdk::label_t, sdk::label_t> gt_of;  // predicted -> ground truth
    for (const auto& [gt_id, predicted] : matching) gt_of[predicted] = gt_id;

    const exporters::MeshOptions options;
    double seconds = 0, cpu_seconds = 0;
    nlohmann::json rows = nlohmann::json::array();
    std::size_t meshed = 0, within = 0, eligible = 0;
    std::vector<double> chamfers;
    for (const scene::ObjectNode& node : graph.objects()) {
      const core::Timer timer;
      const std::clock_t cpu = std::clock();
      const exporters::TriangleMesh mesh = exporters::ReconstructObjectMesh(graph.field(), node, options);
      const double object_seconds = timer.Seconds();
      seconds += object_seconds;
      cpu_seconds += double(std::clock() - cpu) / CLOCKS_PER_SEC;
      const bool has_mesh = !mesh.triangles.empty();
      eligible += node.count() >= static_cast<std::size_t>(options.min_points);
      meshed += has_mesh;
      double overhang = 0;
      nlohmann::json chamfer = nullptr;
      const auto gt_id = gt_of.find(node.id);
      if (has_mesh) {
        scene::Bounds box;
        for (std::size_t k = 0; k < mesh.vertices.size() / 3; ++k) box.Add(&mesh.vertices[k * 3]);
        for (int a = 0; a < 3; ++a) {
          overhang = std::max({overhang, double(node.bounds.min[a]) - box.min[a], double(box.max[a]) - node.bounds.max[a]});
        }
        within += overhang <= 0.05;
        if (gt_id != gt_of.end()) {
          std::vector<float> truth;
          for (std::size_t i = 0; i < gt.labels.size(); ++i) {
            if (gt.labels[i] == gt_id->second) truth.insert(truth.end(), &gt.xyz[i * 3], &gt.xyz[i * 3 + 3]);
          }
          if (!truth.empty()) {
            chamfer = eval::Chamfer(SampleSurface(mesh, samples), truth).chamfer;
            chamfers.push_back(chamfer.get<double>());
          }
        }
      }
      rows.push_back({{"id", node.id},
                      {"gaussians", node.count()},
                      {"gt_id", gt_id == gt_of.end() ? nlohmann::json(nullptr) : nlohmann::json(gt_id->second)},
                      {"class", gt_id != gt_of.end() && gt_class.contains(gt_id->second) ? gt_class[gt_id->second] : ""},
                      {"triangles", mesh.triangles.size() / 3},
                      {"overhang", overhang},
                      {"chamfer", chamfer},
                      {"seconds", object_seconds}});
    }
    std::sort(chamfers.begin(), chamfers.end());
    const double median = chamfers.empty() ? 0 : chamfers[chamfers.size() / 2];
    const nlohmann::json doc = {{"field", field_path},          {"objects", graph.objects().size()},
                                {"eligible", eligible},         {"meshed", meshed},
                                {"within_5cm", within},         {"seconds", seconds},
                                {"cpu_seconds", cpu_seconds},   {"median_chamfer", median},
                                {"rows", rows}};
    if (json) {
      std::printf("%s\n", doc.dump(2).c_str());
      return 0;
    }
    std::printf("%-4s %-16s %9s %9s %9s %9s %8s\n", "id", "class (gt)", "Gaussians", "triangles", "overhang", "Chamfer",
                "seconds");
    for (const auto& r : rows) {
      std::printf("%-4d %-16s %9zu %9zu %8.3fm %9s %8.2f\n", r["id"].get<int>(), r["class"].get<std::string>().c_str(),
                  r["gaussians"].get<std::size_t>(), r["triangles"].get<std::size_t>(), r["overhang"].get<double>(),
                  r["chamfer"].is_null() ? "-" : (std::to_string(r["chamfer"].get<double>()).substr(0, 6) + "m").c_str(),
                  r["seconds"].get<double>());
    }
    std::printf("%zu of %zu objects with >= %d samples meshed, %zu within 5 cm of their Gaussians' box; median Chamfer "
                "%.4f m; reconstruction %.2f s wall, %.2f s CPU\n",
                meshed, eligible, options.min_points, within, median, seconds, cpu_seconds);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mesh: %s\n", e.what());
    return 1;
  }
}

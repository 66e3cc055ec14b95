// bench_clean: what per-object cleaning (scene/object_cleaning.h) does to a field against its
// dataset's 3D ground truth: mIoU_3D before and after, and per object the ratio of its box volume
// to the box of the ground-truth object it is matched to, before and after, with the Gaussians
// moved and the time taken. The box is the one objects.json and the viewer show (the body box,
// scene::BodyBounds); the box of every centre is reported beside it.
//   bench_clean --field FIELD.ply --dataset DIR [--gamma 0.05] [--neighbours K --radius-factor R --max-fraction F --far-factor D] [--json]
// Run it on a field trained without the run's cleaning pass (`clean: false` in the scene config)
// to see the pass's effect; on a cleaned field it shows what is left. Box volumes take every side
// as at least 5 cm, so flat objects (walls, rugs, posters) get a finite ratio.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/eval/field_metrics.h"
#include "framework/io/dataset.h"
#include "framework/scene/field_ply.h"
#include "framework/scene/object_cleaning.h"
#include "framework/scene/scene_graph.h"

namespace {
using namespace ccgs;

constexpr double kMinSide = 0.05;

double Volume(const scene::Bounds& b) {
  if (b.empty()) return 0;
  double v = 1;
  for (int a = 0; a < 3; ++a) v *= std::max(kMinSide, double(b.max[a]) - b.min[a]);
  return v;
}

std::map<sdk::label_t, scene::Bounds> BoxesOf(std::span<const float> xyz, std::span<const sdk::label_t> labels) {
  std::map<sdk::label_t, scene::Bounds> boxes;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] != sdk::kNoObject) boxes[labels[i]].Add(&xyz[i * 3]);
  }
  return boxes;
}

// The body box of every object of the field, as objects.json gives it.
std::map<sdk::label_t, scene::Bounds> BodyBoxesOf(const sdk::GaussianField& field) {
  std::map<sdk::label_t, std::vector<std::uint32_t>> members;
  for (std::uint32_t i = 0; i < field.labels.size(); ++i) {
    if (field.labels[i] != sdk::kNoObject) members[field.labels[i]].push_back(i);
  }
  std::map<sdk::label_t, scene::Bounds> boxes;
  for (const auto& [id, gaussians] : members) boxes[id] = scene::BodyBounds(field, gaussians);
  return boxes;
}

struct Scored {
  double miou = 0;
  std::map<sdk::label_t, sdk::label_t> matched;     // ground-truth id -> predicted label
  std::map<sdk::label_t, double> ratio;             // ground-truth id -> body box volume ratio
  std::map<sdk::label_t, double> ratio_all;         // ground-truth id -> every centre's box volume ratio
};

Scored Score(const sdk::GaussianField& field, const sdk::SegmentedPointCloud& gt, double gamma,
             const std::map<sdk::label_t, scene::Bounds>& gt_boxes) {
  eval::Miou3dOptions options;
  options.gamma = gamma;
  const eval::Miou3dResult r = eval::Miou3d(field.means, field.labels, gt.xyz, gt.labels, options);
  Scored s;
  s.miou = r.miou;
  s.matched = r.matched;
  const auto bodies = BodyBoxesOf(field);
  const auto boxes = BoxesOf(field.means, field.labels);
  for (const auto& [gt_id, predicted] : r.matched) {
    const auto body = bodies.find(predicted);
    const auto gt_box = gt_boxes.find(gt_id);
    if (body == bodies.end() || gt_box == gt_boxes.end()) continue;
    s.ratio[gt_id] = Volume(body->second) / Volume(gt_box->second);
    s.ratio_all[gt_id] = Volume(boxes.at(predicted)) / Volume(gt_box->second);
  }
  return s;
}

// Share of the matched ground-truth objects (among `ids`) whose ratio is at most `limit`.
double ShareWithin(const std::map<sdk::label_t, double>& ratio, const std::vector<sdk::label_t>& ids, double limit) {
  std::size_t n = 0, within = 0;
  for (const sdk::label_t id : ids) {
    const auto it = ratio.find(id);
    if (it == ratio.end()) continue;
    ++n;
    within += it->second <= limit;
  }
  return n ? double(within) / n : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_clean: per-object cleaning against a dataset's 3D ground truth");
  std::string field_path, dataset_path;
  double gamma = 0.05;
  bool json = false;
  scene::CleanOptions clean_options;
  app.add_option("--neighbours", clean_options.neighbours, "Neighbourhood vote over this many nearest Gaussians (0: off)")->capture_default_str();
  app.add_option("--radius-factor", clean_options.radius_factor, "Cluster radius in spacings")->capture_default_str();
  app.add_option("--max-fraction", clean_options.max_fraction, "Largest stray, as a share of the main body")->capture_default_str();
  app.add_option("--tiny-fraction", clean_options.tiny_fraction, "Largest unsurrounded stray that goes to unlabelled, as a share of the main body")->capture_default_str();
  app.add_option("--far-factor", clean_options.far_factor, "Smallest stray distance, in spacings")->capture_default_str();
  app.add_option("--field", field_path, "Field file")->required();
  app.add_option("--dataset", dataset_path, "Dataset with a labelled ground-truth point cloud (ccgs generate's room)")->required();
  app.add_option("--gamma", gamma, "mIoU_3D distance threshold (scene units)")->capture_default_str();
  app.add_flag("--json", json, "Print the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    scene::FieldMetadata metadata;
    sdk::GaussianField field = scene::ReadFieldPly(field_path, &metadata);
    io::DatasetOptions dataset_options;
    dataset_options.path = dataset_path;
    const auto dataset = io::OpenDataset(dataset_options);
    CCGS_CHECK_INPUT(dataset->HasPointCloud(), dataset_path << ": no labelled ground-truth point cloud");
    const sdk::SegmentedPointCloud gt = dataset->LoadPointCloud();
    std::map<sdk::label_t, std::string> gt_class;
    std::vector<sdk::label_t> structure;
    if (dataset->HasObjects()) {
      const auto objects = dataset->LoadObjects();
      for (const auto& o : objects) gt_class[o.id] = o.class_name;
      structure = eval::StructureObjects(objects);
    }
    const auto gt_boxes = BoxesOf(gt.xyz, gt.labels);
    std::vector<sdk::label_t> all_ids, object_ids;
    for (const auto& [id, box] : gt_boxes) {
      all_ids.push_back(id);
      if (std::find(structure.begin(), structure.end(), id) == structure.end()) object_ids.push_back(id);
    }

    const Scored before = Score(field, gt, gamma, gt_boxes);
    const core::Timer timer;
    const scene::CleanSummary clean = scene::CleanObjectLabels(field, clean_options);
    const double seconds = timer.Seconds();
    const Scored after = Score(field, gt, gamma, gt_boxes);
    std::map<sdk::label_t, std::size_t> moved;
    for (const auto& o : clean.objects) moved[o.id] = o.moved;

    nlohmann::json rows = nlohmann::json::array();
    for (const sdk::label_t id : all_ids) {
      const auto b = before.ratio.find(id), a = after.ratio.find(id);
      const auto p = before.matched.find(id);
      rows.push_back({{"gt_id", id},
                      {"class", gt_class.contains(id) ? gt_class[id] : std::string()},
                      {"structure", std::find(structure.begin(), structure.end(), id) != structure.end()},
                      {"predicted", p == before.matched.end() ? nlohmann::json(nullptr) : nlohmann::json(p->second)},
                      {"moved", p == before.matched.end() ? 0u : moved[p->second]},
                      {"ratio_before", b == before.ratio.end() ? nlohmann::json(nullptr) : nlohmann::json(b->second)},
                      {"ratio_after", a == after.ratio.end() ? nlohmann::json(nullptr) : nlohmann::json(a->second)},
                      {"ratio_after_every_centre",
                       after.ratio_all.contains(id) ? nlohmann::json(after.ratio_all.at(id)) : nlohmann::json(nullptr)}});
    }
    const nlohmann::json doc = {
        {"field", field_path},
        {"gaussians", field.size()},
        {"gamma", gamma},
        {"spacing", clean.spacing},
        {"radius", clean.radius},
        {"min_distance", clean.min_distance},
        {"moved", clean.moved},
        {"seconds", seconds},
        {"miou3d_before", before.miou * 100},
        {"miou3d_after", after.miou * 100},
        {"voted", clean.voted},
        {"objects_within_1_5x_before", ShareWithin(before.ratio, object_ids, 1.5)},
        {"objects_within_1_5x_after", ShareWithin(after.ratio, object_ids, 1.5)},
        {"all_within_1_5x_before", ShareWithin(before.ratio, all_ids, 1.5)},
        {"all_within_1_5x_after", ShareWithin(after.ratio, all_ids, 1.5)},
        {"objects_within_1_5x_before_every_centre", ShareWithin(before.ratio_all, object_ids, 1.5)},
        {"objects_within_1_5x_after_every_centre", ShareWithin(after.ratio_all, object_ids, 1.5)},
        {"objects", rows}};
    if (json) {
      std::printf("%s\n", doc.dump(2).c_str());
      return 0;
    }
    std::printf("%-5s %-16s %-9s %6s %12s %12s %12s\n", "gt", "class", "predicted", "moved", "box before", "box after",
                "all after");
    for (const auto& r : rows) {
      auto ratio = [](const nlohmann::json& v) { return v.is_null() ? std::string("-") : std::to_string(v.get<double>()).substr(0, 6) + "x"; };
      std::printf("%-5d %-16s %-9s %6zu %12s %12s %12s%s\n", r["gt_id"].get<int>(), r["class"].get<std::string>().c_str(),
                  r["predicted"].is_null() ? "-" : std::to_string(r["predicted"].get<int>()).c_str(),
                  r["moved"].get<std::size_t>(), ratio(r["ratio_before"]).c_str(), ratio(r["ratio_after"]).c_str(),
                  ratio(r["ratio_after_every_centre"]).c_str(),
                  r["structure"].get<bool>() ? "  (structure)" : "");
    }
    std::printf("moved %zu of %zu Gaussians (%zu by the neighbourhood vote) in %.2f s (spacing %.4f, radius %.4f, strays beyond %.4f)\n",
                clean.moved, field.size(), clean.voted, seconds, clean.spacing, clean.radius, clean.min_distance);
    std::printf("mIoU_3D (gamma %.3f): %.2f -> %.2f\n", gamma, before.miou * 100, after.miou * 100);
    std::printf("objects (not wall/floor/ceiling) with box <= 1.5x ground truth: %.0f%% -> %.0f%%; all: %.0f%% -> %.0f%%\n",
                100 * ShareWithin(before.ratio, object_ids, 1.5), 100 * ShareWithin(after.ratio, object_ids, 1.5),
                100 * ShareWithin(before.ratio, all_ids, 1.5), 100 * ShareWithin(after.ratio, all_ids, 1.5));
    std::printf("the same with boxes of every centre: objects %.0f%% -> %.0f%%\n",
                100 * ShareWithin(before.ratio_all, object_ids, 1.5), 100 * ShareWithin(after.ratio_all, object_ids, 1.5));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_clean: %s\n", e.what());
    return 1;
  }
}

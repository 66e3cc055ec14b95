// bench_association: measures the association targets.
//   Quality: the generated room (objects leave the view and come back), masks from the noisy
//   ground-truth model at default noise; mIoU_s and mIoU_m of no association, the 2D baseline, the
//   paper's adjacent-frame pointmap association and the accumulated-field mode (plus the oracle
//   that gives every mask the true id of its majority).
//   Speed: time per frame pair on one core (nearest-neighbour search included) and a whole
//   sequence on two cores at 640x480, with peak memory.
//
//   Masks per frame: the speed sequence's first frames cut into K square tiles each (K masks per
//   frame, every one overlapping a few of the next frame's), the time per frame for each K of
//   --masks-per-frame: what the CCGS_MAX_MASKS_PER_FRAME limit is set from (<= 10 s per frame).
//
//   bench_association [--frames 120 --width 320 --height 240] [--speed-frames 200] [--json]
//   bench_association --skip-quality --skip-speed --masks-per-frame 256,1024,4096
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/eval/mask_metrics.h"
#include "framework/io/dataset.h"
#include "framework/synth/generate.h"
#include "plugins/association/label_field.h"
#include "plugins/association/pointmap_association.h"
#include "plugins/association/video2d_association.h"
#include "plugins/common/mask_set.h"
#include "plugins/pointmap_depth/depth_pointmap.h"
#include "plugins/segmenter_noisy_gt/noisy_masks.h"
#include "plugins/segmenter_rgbd/rgbd_segmentation.h"

namespace ccgs::association {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using pointmap_depth::DepthToPointmap;
using segmenter_noisy_gt::MakeNoisyMasks;
using segmenter_noisy_gt::MaskNoiseOptions;
using segmenter_noisy_gt::MaskNoiseSchema;
using segmenter_rgbd::SegmentRgbd;

struct Sequence {
  std::vector<sdk::Frame> frames;
  std::vector<sdk::LabelImage> gt;
  std::vector<sdk::MaskSet> masks;
  std::vector<sdk::Pointmap> pointmaps;
  std::vector<io::ObjectInfo> objects;  // ground-truth ids and class names, when the dataset has them
};

// Generates (or reuses) the room at `dir` and prepares noisy masks and depth pointmaps.
Sequence Prepare(const synth::GenerateOptions& gen, const fs::path& dir, const MaskNoiseOptions& noise, bool reuse) {
  if (!(reuse && fs::exists(dir / "traj_w_c.txt"))) synth::GenerateRoom(gen, dir.string());
  io::DatasetOptions options;
  options.path = dir.string();
  auto dataset = io::OpenDataset(options);
  Sequence s;
  s.frames = dataset->LoadFrames();
  if (dataset->HasObjects()) s.objects = dataset->LoadObjects();
  s.gt.resize(s.frames.size());
  s.masks.resize(s.frames.size());
  s.pointmaps.resize(s.frames.size());
  core::ParallelFor(static_cast<std::int64_t>(s.frames.size()), [&](std::int64_t i) {
    s.gt[i] = dataset->LoadInstanceMasks(static_cast<int>(i)).labels;
    s.masks[i] = plugins::MakeMaskSet(s.frames[i].index, MakeNoisyMasks(s.gt[i], noise, s.frames[i].index));
  });
  for (std::size_t i = 0; i < s.frames.size(); ++i) s.pointmaps[i] = DepthToPointmap(s.frames[i], {});
  return s;
}

json Scores(const std::vector<sdk::LabelImage>& predicted, const std::vector<sdk::LabelImage>& gt, double seconds) {
  const eval::MaskScores m = eval::ScoreMasks(predicted, gt);
  return {{"miou_s", 100 * m.miou_s}, {"miou_m", 100 * m.miou_m}, {"drop", 100 * (m.miou_s - m.miou_m)},
          {"objects", m.pred_objects}, {"gt_objects", m.gt_objects}, {"seconds", seconds}};
}

std::vector<sdk::LabelImage> Labels(const std::vector<sdk::MaskSet>& masks) {
  std::vector<sdk::LabelImage> out;
  for (const auto& m : masks) out.push_back(m.labels);
  return out;
}

// Every mask takes the true id of the majority of its pixels.
std::vector<sdk::LabelImage> Oracle(const Sequence& s) {
  std::vector<sdk::LabelImage> out;
  for (std::size_t f = 0; f < s.masks.size(); ++f) {
    std::map<sdk::label_t, std::map<sdk::label_t, int>> votes;
    const auto& l = s.masks[f].labels.pixels;
    for (std::size_t p = 0; p < l.size(); ++p) {
      if (l[p]) ++votes[l[p]][s.gt[f].pixels[p]];
    }
    std::map<sdk::label_t, sdk::label_t> best;
    for (const auto& [m, h] : votes) {
      best[m] = std::max_element(h.begin(), h.end(), [](auto& a, auto& b) { return a.second < b.second; })->first;
    }
    sdk::LabelImage o = s.masks[f].labels;
    for (auto& v : o.pixels) {
      if (v) v = best[v];
    }
    out.push_back(std::move(o));
  }
  return out;
}

// CPU time of the whole process: on a machine shared with other work, wall time overstates what
// the association needs; CPU time does not count the time other processes held the cores.
double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

json RunPointmap(const Sequence& s, const PointmapAssociationOptions& options, sdk::AssociationResult* keep = nullptr) {
  sdk::AssociationResult r;
  const core::Timer timer;
  const double cpu0 = ProcessCpuSeconds();
  PointmapAssociation(options).Run({s.frames, s.masks, s.pointmaps}, {}, &r);
  const double seconds = timer.Seconds();
  const double cpu = ProcessCpuSeconds() - cpu0;
  json j = Scores(Labels(r.masks), s.gt, seconds);
  j["cpu_seconds"] = cpu;
  j["cpu_ms_per_frame"] = s.frames.empty() ? 0.0 : 1e3 * cpu / s.frames.size();
  for (const auto& [k, v] : r.summary.figures) j["figures"][k] = v;
  if (keep) *keep = std::move(r);
  return j;
}

// The first `frames` frames of `s` with their masks replaced by a grid of about `count` square
// tiles (ids 1..count, row-major); the ground truth becomes the tiles too.
Sequence Tiled(const Sequence& s, std::size_t frames, int count) {
  Sequence t;
  frames = std::min(frames, s.frames.size());
  t.frames.assign(s.frames.begin(), s.frames.begin() + static_cast<std::ptrdiff_t>(frames));
  t.pointmaps.assign(s.pointmaps.begin(), s.pointmaps.begin() + static_cast<std::ptrdiff_t>(frames));
  for (const sdk::Frame& f : t.frames) {
    const int w = f.rgb.width, h = f.rgb.height;
    const int side = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(w) * h / count)));
    const int columns = (w + side - 1) / side;
    sdk::LabelImage labels(w, h, 1);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) labels.at(x, y)[0] = static_cast<sdk::label_t>(1 + (y / side) * columns + x / side);
    }
    t.gt.push_back(labels);
    t.masks.push_back(plugins::MakeMaskSet(f.index, labels));
  }
  return t;
}

json RunVideo2d(const Sequence& s, double max_cost) {
  sdk::AssociationResult r;
  Video2dAssociationOptions options;
  options.max_cost = max_cost;
  const core::Timer timer;
  Video2dAssociation(options).Run({s.frames, s.masks, {}}, {}, &r);
  return Scores(Labels(r.masks), s.gt, timer.Seconds());
}

// Without ground truth: how often a pixel's id agrees with the majority id of its voxel over the
// whole sequence (1 = every 3D point keeps one id in every view).
double LabelPurity(const std::vector<sdk::MaskSet>& masks, const std::vector<sdk::Pointmap>& pointmaps, float voxel) {
  LabelField field(voxel);
  auto each = [&](auto&& body) {
    for (std::size_t f = 0; f < masks.size(); ++f) {
      const auto& l = masks[f].labels.pixels;
      for (std::size_t p = 0; p < l.size(); p += 3) {
        if (l[p] != sdk::kNoObject && pointmaps[f].confidence[p] > 0) body(&pointmaps[f].xyz[p * 3], l[p]);
      }
    }
  };
  each([&](const float* xyz, sdk::label_t l) { field.Add(xyz, nullptr, l); });
  LabelUnion none;
  std::int64_t agree = 0, total = 0;
  each([&](const float* xyz, sdk::label_t l) {
    ++total;
    agree += field.MajorityLabel(field.Find(xyz), none) == l;
  });
  return total ? static_cast<double>(agree) / total : 0.0;
}

json Unsupervised(const std::vector<sdk::MaskSet>& masks, const std::vector<sdk::Pointmap>& pointmaps, double seconds) {
  std::set<sdk::label_t> ids;
  std::size_t per_frame = 0;
  for (const auto& m : masks) {
    per_frame += m.masks.size();
    for (const auto& info : m.masks) ids.insert(info.id);
  }
  return {{"objects", ids.size()}, {"masks_per_frame", masks.empty() ? 0.0 : double(per_frame) / masks.size()},
          {"label_purity_3d", LabelPurity(masks, pointmaps, 0.03f)}, {"seconds", seconds}};
}

// Real RGB-D data without ground truth: segmenter_rgbd masks, depth pointmaps, every associator.
json RunRealData(const std::string& path) {
  io::DatasetOptions options;
  options.path = path;
  auto dataset = io::OpenDataset(options);
  Sequence s;
  s.frames = dataset->LoadFrames();
  s.masks.resize(s.frames.size());
  core::Timer t;
  core::ParallelFor(static_cast<std::int64_t>(s.frames.size()), [&](std::int64_t i) {
    s.masks[i] = plugins::MakeMaskSet(s.frames[i].index, SegmentRgbd(s.frames[i], {}));
  });
  json out;
  out["path"] = path;
  out["frames"] = s.frames.size();
  out["width"] = s.frames.empty() ? 0 : s.frames[0].camera.width;
  out["segment_seconds"] = t.Seconds();
  for (const auto& f : s.frames) s.pointmaps.push_back(DepthToPointmap(f, {}));
  out["methods"]["none"] = Unsupervised(s.masks, s.pointmaps, 0);
  sdk::AssociationResult r;
  t.Restart();
  Video2dAssociation({}).Run({s.frames, s.masks, {}}, {}, &r);
  out["methods"]["video2d"] = Unsupervised(r.masks, s.pointmaps, t.Seconds());
  PointmapAssociationOptions adjacent;
  adjacent.mode = AssociationMode::kAdjacent;
  t.Restart();
  PointmapAssociation(adjacent).Run({s.frames, s.masks, s.pointmaps}, {}, &r);
  out["methods"]["pointmap_adjacent"] = Unsupervised(r.masks, s.pointmaps, t.Seconds());
  t.Restart();
  PointmapAssociation({}).Run({s.frames, s.masks, s.pointmaps}, {}, &r);
  out["methods"]["pointmap_accumulated"] = Unsupervised(r.masks, s.pointmaps, t.Seconds());
  for (const auto& [k, v] : r.summary.figures) out["methods"]["pointmap_accumulated"]["figures"][k] = v;
  return out;
}

}  // namespace
}  // namespace ccgs::association

int main(int argc, char** argv) {
  using namespace ccgs;
  using namespace ccgs::association;
  using segmenter_noisy_gt::MaskNoiseOptions;
  using segmenter_rgbd::SegmentRgbd;
  CLI::App app("Association benchmark: quality on the generated room under noisy masks, and speed");
  synth::GenerateOptions quality;
  quality.frames = 120;
  quality.width = 320;
  quality.height = 240;
  int speed_frames = 200, speed_width = 640, speed_height = 480;
  std::string work_dir;
  bool json_output = false, skip_speed = false, skip_quality = false, reuse = false;
  MaskNoiseOptions noise;
  std::vector<std::string> custom;
  bool detail = false, quick = false;
  std::string real_data;
  app.add_option("--real-data", real_data, "also run on a real RGB-D sequence (no ground truth), e.g. sevenscenes-50");
  app.add_option("--assoc", custom, "key=value options of an extra accumulated-mode run 'pointmap_custom'");
  app.add_flag("--quick", quick, "quality: only no association, the oracle, the default method and --assoc");
  app.add_flag("--detail", detail, "per ground-truth object: the ids the default method gave it");
  app.add_option("--frames", quality.frames, "quality sequence length");
  app.add_option("--width", quality.width, "quality sequence width");
  app.add_option("--height", quality.height, "quality sequence height");
  app.add_option("--seed", quality.seed, "scene seed");
  app.add_option("--preset", quality.preset, "room or hard");
  app.add_option("--noise-seed", noise.seed, "mask noise seed");
  app.add_option("--speed-frames", speed_frames, "speed sequence length");
  app.add_option("--speed-width", speed_width);
  app.add_option("--speed-height", speed_height);
  app.add_option("--work-dir", work_dir, "where generated rooms go (default: a temporary folder, removed)");
  app.add_flag("--reuse", reuse, "reuse rooms already generated in --work-dir");
  app.add_flag("--skip-speed", skip_speed);
  std::vector<int> masks_per_frame;
  app.add_option("--masks-per-frame", masks_per_frame, "mask counts per frame to time (tiles of the speed sequence)")
      ->delimiter(',')
      ->check(CLI::Range(1, 1 << 20));
  app.add_flag("--skip-quality", skip_quality);
  app.add_flag("--json", json_output, "print the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    core::SetQuiet(true);
    const bool temporary = work_dir.empty();
    const fs::path root = temporary ? fs::temp_directory_path() / ("ccgs_bench_association_" + std::to_string(::getpid()))
                                    : fs::path(work_dir);
    fs::create_directories(root);
    nlohmann::json out;
    out["threads"] = core::ThreadCount();
    if (!skip_quality) {
      core::Timer t;
      const Sequence s = Prepare(quality, root / "quality", noise, reuse);
      auto& q = out["quality"];
      q["frames"] = s.frames.size();
      q["width"] = quality.width;
      q["height"] = quality.height;
      q["prepare_seconds"] = t.Seconds();
      std::map<sdk::label_t, std::string> classes;
      for (const auto& o : s.objects) classes[o.id] = o.class_name;
      q["methods"]["none"] = Scores(Labels(s.masks), s.gt, 0);
      q["methods"]["oracle"] = Scores(Oracle(s), s.gt, 0);
      if (!quick) {
        q["methods"]["video2d"] = RunVideo2d(s, Video2dAssociationOptions{}.max_cost);
        {
          // segmenter_rgbd on the same frames: its per-view quality and what association makes of it.
          Sequence rgbd = s;
          core::ParallelFor(static_cast<std::int64_t>(rgbd.frames.size()), [&](std::int64_t i) {
            rgbd.masks[i] = plugins::MakeMaskSet(rgbd.frames[i].index, SegmentRgbd(rgbd.frames[i], {}));
          });
          q["methods"]["rgbd_none"] = Scores(Labels(rgbd.masks), rgbd.gt, 0);
          q["methods"]["rgbd_video2d"] = RunVideo2d(rgbd, Video2dAssociationOptions{}.max_cost);
          q["methods"]["rgbd_pointmap_accumulated"] = RunPointmap(rgbd, {});
        }
        // The baseline at its best threshold, so the comparison is fair to it.
        double best_video = -1, best_cost = 0;
        for (double c : {0.3, 0.5, 0.7, 0.8, 0.9}) {
          const double m = RunVideo2d(s, c)["miou_m"];
          if (m > best_video) best_video = m, best_cost = c;
        }
        q["methods"]["video2d_best"] = RunVideo2d(s, best_cost);
        q["methods"]["video2d_best"]["max_cost"] = best_cost;
        PointmapAssociationOptions adjacent;
        adjacent.mode = AssociationMode::kAdjacent;
        q["methods"]["pointmap_adjacent"] = RunPointmap(s, adjacent);
        PointmapAssociationOptions plain;  // accumulated field, paper rule only
        plain.join_fraction = 1;
        plain.split_share = 1;
        plain.merge_min_frames = 0;
        plain.refine = false;
        q["methods"]["pointmap_accumulated_plain"] = RunPointmap(s, plain);
        PointmapAssociationOptions no_refine;
        no_refine.refine = false;
        q["methods"]["pointmap_accumulated_no_refine"] = RunPointmap(s, no_refine);
      }
      sdk::AssociationResult ours_result;
      q["methods"]["pointmap_accumulated"] = RunPointmap(s, {}, &ours_result);
      if (!custom.empty()) {
        std::vector<std::pair<std::string, std::string>> values;
        for (const auto& kv : custom) {
          const auto eq = kv.find('=');
          CCGS_CHECK_INPUT(eq != std::string::npos, "--assoc " << kv << ": expected key=value");
          values.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
        }
        const PointmapAssociationOptions o = PointmapAssociationSchema().Parse(values);
        q["methods"]["pointmap_custom"] = RunPointmap(s, o, detail ? &ours_result : nullptr);
      }
      const eval::MaskScores scores = eval::ScoreMasks(Labels(ours_result.masks), s.gt);
      const eval::SurfacePieces surfaces = eval::CountSurfacePieces(scores, eval::StructureObjects(s.objects));
      if (detail) {
        // Per ground-truth object: the id mIoU_m gave it, its IoU, and the ids on its pixels (share of
        // the object, then share of the id's own pixels that lie on it).
        std::map<sdk::label_t, std::int64_t> pred_area;
        for (const auto& m : ours_result.masks) {
          for (sdk::label_t l : m.labels.pixels) pred_area[l] += l != sdk::kNoObject;
        }
        for (const eval::ObjectScore& o : scores.objects) {
          json& d = q["detail"][std::to_string(o.gt)];
          d["class"] = classes.count(o.gt) ? classes.at(o.gt) : "";
          d["pred"] = o.pred;
          d["iou"] = 100 * o.iou;
          d["pieces"] = eval::Pieces(o, eval::kPieceShare);
          std::string ids;
          for (const eval::IdOnObject& id : o.ids) {
            if (id.pixels < 0.01 * o.area) break;
            char part[64];
            std::snprintf(part, sizeof part, " %d:%.0f%%/%.0f%%", id.pred, 100.0 * id.pixels / o.area,
                          100.0 * id.pixels / pred_area[id.pred]);
            ids += part;
          }
          d["ids"] = ids;
        }
      }
      const json& ours = q["methods"]["pointmap_accumulated"];
      const double objects = ours["objects"], gt_objects = ours["gt_objects"], drop = ours["drop"];
      // Fragmentation: ids at most 1.5 times the true count, mIoU_m >= 68, mIoU_s - mIoU_m <= 5.
      q["targets"] = {{"ids_per_object", objects / std::max(1.0, gt_objects)},
                      {"ids_met", objects <= 1.5 * gt_objects},
                      {"miou_m_met", ours["miou_m"].get<double>() >= 68},
                      {"miou_s_minus_miou_m", drop},
                      {"drop_met", drop <= 5},
                      // Walls, floor and ceiling: each one id (eval::Pieces, 5% of its pixels).
                      {"surfaces", surfaces.surfaces},
                      {"surfaces_in_one_id", surfaces.in_one_id},
                      {"surface_most_pieces", surfaces.most_pieces},
                      {"surfaces_met", surfaces.in_one_id == surfaces.surfaces}};
      if (!quick) {
        const double gain = ours["miou_m"].get<double>() - q["methods"]["video2d"]["miou_m"].get<double>();
        q["targets"]["miou_m_gain_over_video2d"] = gain;
        q["targets"]["miou_m_gain_over_video2d_best"] =
            ours["miou_m"].get<double>() - q["methods"]["video2d_best"]["miou_m"].get<double>();
        q["targets"]["gain_met"] = gain >= 15;
      }
    }
    if (!skip_speed) {
      synth::GenerateOptions gen = quality;
      gen.frames = speed_frames;
      gen.width = speed_width;
      gen.height = speed_height;
      gen.write_mesh = false;
      core::Timer t;
      const Sequence s = Prepare(gen, root / "speed", noise, reuse);
      auto& sp = out["speed"];
      sp["frames"] = s.frames.size();
      sp["width"] = speed_width;
      sp["height"] = speed_height;
      sp["prepare_seconds"] = t.Seconds();
      const int threads = core::ThreadCount();
      core::SetThreadCount(1);
      for (auto [name, mode, search] : {std::tuple{"adjacent_kdtree", AssociationMode::kAdjacent, NeighbourSearch::kKdTree},
                                        std::tuple{"adjacent_voxel", AssociationMode::kAdjacent, NeighbourSearch::kVoxelHash},
                                        std::tuple{"accumulated", AssociationMode::kAccumulated, NeighbourSearch::kKdTree}}) {
        PointmapAssociationOptions o;
        o.mode = mode;
        o.search = search;
        const nlohmann::json r = RunPointmap(s, o);
        sp["one_core_ms_per_frame"][name] = r["figures"]["ms_per_frame"];
        sp["one_core_cpu_ms_per_frame"][name] = r["cpu_ms_per_frame"];
      }
      core::SetThreadCount(std::min(2, std::max(1, threads)));
      sdk::AssociationResult result;
      const nlohmann::json r = RunPointmap(s, {}, &result);
      sp["two_cores_sequence_seconds"] = r["seconds"];
      sp["two_cores_sequence_cpu_seconds"] = r["cpu_seconds"];
      sp["two_cores_miou_m"] = r["miou_m"];
      sp["two_cores_sequence_seconds_met"] = r["seconds"].get<double>() <= 10.0;
      sp["one_core_frame_pair_ms_met"] = sp["one_core_ms_per_frame"]["accumulated"].get<double>() <= 30.0 &&
                                          sp["one_core_ms_per_frame"]["adjacent_kdtree"].get<double>() <= 30.0;
      sp["one_core_frame_pair_cpu_ms_met"] = sp["one_core_cpu_ms_per_frame"]["accumulated"].get<double>() <= 30.0 &&
                                              sp["one_core_cpu_ms_per_frame"]["adjacent_kdtree"].get<double>() <= 30.0;
      sp["load_average_at_end"] = [] {
        double load[1] = {0};
        return getloadavg(load, 1) == 1 ? load[0] : -1.0;
      }();
      std::size_t output_bytes = 0;
      for (const auto& m : result.masks) output_bytes += m.labels.pixels.size() * sizeof(sdk::label_t);
      sp["output_masks_mb"] = output_bytes / 1048576.0;
      std::size_t input_bytes = 0;
      for (std::size_t i = 0; i < s.frames.size(); ++i) {
        input_bytes += s.frames[i].rgb.pixels.size() + s.frames[i].depth.pixels.size() * 4 +
                       s.masks[i].labels.pixels.size() * 4 + s.pointmaps[i].xyz.size() * 4 +
                       s.pointmaps[i].confidence.size() * 4 + s.gt[i].pixels.size() * 4;
      }
      sp["inputs_in_memory_mb"] = input_bytes / 1048576.0;
      sp["peak_memory_mb"] = core::PeakMemoryBytes() / 1048576.0;
      core::SetThreadCount(threads);
    }
    if (!masks_per_frame.empty()) {
      synth::GenerateOptions gen = quality;
      gen.frames = 6;
      gen.width = speed_width;
      gen.height = speed_height;
      gen.write_mesh = false;
      const Sequence s = Prepare(gen, root / "tiles", noise, reuse);
      const int threads = core::ThreadCount();
      core::SetThreadCount(std::min(2, std::max(1, threads)));
      for (const int count : masks_per_frame) {
        const Sequence tiled = Tiled(s, 6, count);
        const nlohmann::json r = RunPointmap(tiled, {});
        const double ms = 1e3 * r["seconds"].get<double>() / static_cast<double>(tiled.frames.size());
        out["masks_per_frame"].push_back({{"masks", tiled.masks.front().masks.size()},
                                          {"frames", tiled.frames.size()},
                                          {"ms_per_frame", ms},
                                          {"within_10_s", ms <= 1e4}});
        std::fprintf(stderr, "bench_association: %zu masks per frame: %.0f ms per frame\n",
                     tiled.masks.front().masks.size(), ms);
      }
      core::SetThreadCount(threads);
    }
    if (!real_data.empty()) out["real_data"] = RunRealData(real_data);
    if (temporary) fs::remove_all(root);
    if (json_output) {
      std::printf("%s\n", out.dump(2).c_str());
    } else {
      std::printf("%s\n", out.dump(1).c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_association: %s\n", e.what());
    return 1;
  }
  return 0;
}

// `ccgs segment FIELD --dataset DIR [--masks DIR | --segmenter ID] --out DIR`: segments a Gaussian
// field trained elsewhere (Inria 3DGS, gsplat, nerfstudio's ns-export, a ccgs field) without
// retraining it. It builds the scene config — masks from files or a segmenter, pointmaps from the
// dataset's depth or rendered from the field itself, pointmap association, the lift stage
// (org.ccgs.optimizer.lift) reading the field, with --refine its identity-only optimisation — runs
// it as `ccgs run` does and writes the usual result folder (field.ply with label + identity
// columns, masks, exports, summary, report), together with the scene.yaml that `ccgs run` repeats
// it from.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/timer.h"
#include "framework/io/dataset.h"
#include "framework/pipeline/scene_config.h"
#include "framework/scene/field_ply.h"

namespace ccgs::cli {
namespace fs = std::filesystem;
namespace {

#define CCGS_CHECK_USAGE(condition, message) \
  do {                                       \
    if (!(condition)) {                      \
      std::ostringstream usage_message;      \
      usage_message << message;              \
      throw UsageError(usage_message.str()); \
    }                                        \
  } while (false)

struct SegmentArgs {
  std::string field;
  std::string dataset;
  std::string masks;
  std::string segmenter;
  std::vector<std::string> segmenter_options;
  std::string pointmap = "auto";
  std::string associator = "org.ccgs.associator.pointmap";
  std::string out;
  double min_share = 0.5;
  double min_weight = 0.05;
  double w_3d = 1.0;
  std::string device = "cpu";
  bool refine = false;
  int refine_iterations = 300;
  int width = 0, height = 0;
  int test_every = 0;
  std::string exports = "ply,glb,cloud";
  bool json = false;
  RunOptions run;
};

std::string Absolute(const std::string& path) { return fs::absolute(fs::path(path)).lexically_normal().string(); }

// YAML double-quoted scalar (paths may hold ':' or '#').
std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// An Inria 3DGS output folder: point_cloud/iteration_N/point_cloud.ply of the largest N.
fs::path InriaFieldOf(const fs::path& folder) {
  const fs::path clouds = folder / "point_cloud";
  CCGS_CHECK_INPUT(fs::is_directory(clouds), folder.string() << ": a folder is taken as a 3DGS training output, "
                                                                "but it has no point_cloud/ folder (give the .ply)");
  int best = -1;
  fs::path found;
  for (const auto& entry : fs::directory_iterator(clouds)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("iteration_", 0) != 0) continue;
    const std::string digits = name.substr(10);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const int n = std::stoi(digits);
    if (n > best && fs::is_regular_file(entry.path() / "point_cloud.ply")) best = n, found = entry.path() / "point_cloud.ply";
  }
  CCGS_CHECK_INPUT(best >= 0, clouds.string() << ": no iteration_N/point_cloud.ply in it");
  return found;
}

// The COLMAP source an Inria output was trained from: `source_path='...'` in its cfg_args.
std::string InriaSourceOf(const fs::path& folder) {
  std::ifstream in(folder / "cfg_args");
  if (!in) return "";
  std::stringstream text;
  text << in.rdbuf();
  std::smatch match;
  const std::string s = text.str();
  if (std::regex_search(s, match, std::regex("source_path=['\"]([^'\"]*)['\"]"))) return match[1].str();
  return "";
}

std::string PluginId(const std::string& name, const std::string& kind) {
  return name.find('.') == std::string::npos ? "org.ccgs." + kind + "." + name : name;
}

// The scene config of a run. `absolute` writes every path absolute (the scene.yaml kept with the
// result, which `ccgs run` resolves against its own folder); otherwise paths stay as typed, so that
// messages name files the way the user wrote them.
std::string SceneConfigText(const SegmentArgs& a, const std::string& field, const std::string& dataset,
                            const std::string& pointmap, bool absolute) {
  auto path = [absolute](const std::string& p) { return Quoted(absolute ? Absolute(p) : p); };
  std::ostringstream yaml;
  yaml << "# Written by `ccgs segment`; `ccgs run` on this file repeats the run.\n"
       << "dataset:\n  path: " << path(dataset) << "\n";
  if (a.width > 0) yaml << "  width: " << a.width << "\n  height: " << a.height << "\n";
  if (a.test_every > 0) yaml << "  test_every: " << a.test_every << "\n";
  yaml << "output: " << path(a.out) << "\n"
       << "field: " << path(field) << "\n"
       << "segmenter:\n";
  if (!a.masks.empty()) {
    // Mask files are made from the images as stored; a distorted camera's frames are undistorted
    // on load, and so are these masks with them.
    yaml << "  plugin: org.ccgs.segmenter.maskfiles\n  undistort_masks: true\n  options:\n    dir: " << path(a.masks) << "\n";
  } else {
    yaml << "  plugin: " << PluginId(a.segmenter, "segmenter") << "\n";
    if (!a.segmenter_options.empty()) yaml << "  options:\n";
    for (const std::string& kv : a.segmenter_options) {
      const auto eq = kv.find('=');
      yaml << "    " << kv.substr(0, eq) << ": " << Quoted(kv.substr(eq + 1)) << "\n";
    }
  }
  yaml << "pointmap:\n  plugin: " << pointmap << "\n"
       << "associator:\n  plugin: " << PluginId(a.associator, "associator") << "\n"
       << "optimizer:\n  plugin: org.ccgs.optimizer.lift\n  options:\n    min_share: " << a.min_share
       << "\n    min_weight: " << a.min_weight << "\n    w_3d: " << a.w_3d << "\n    device: " << Quoted(a.device) << "\n";
  if (a.refine) yaml << "    refine: true\n    refine_iterations: " << a.refine_iterations << "\n";
  if (!a.exports.empty() && a.exports != "none") yaml << "export:\n  formats: [" << a.exports << "]\n  per_object: true\n";
  return yaml.str();
}

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto a = std::make_shared<SegmentArgs>();
  command.add_option("FIELD", a->field,
                     "The Gaussian field to segment: a 3DGS PLY (Inria 3DGS, gsplat, nerfstudio ns-export, ccgs; SH "
                     "degree 0-3, label and identity columns optional), or an Inria 3DGS output folder "
                     "(point_cloud/iteration_N/point_cloud.ply of the largest N is taken)")
      ->required();
  command.add_option("--dataset", a->dataset,
                     "The posed images the field was trained on (a COLMAP, nerfstudio, Replica or ScanNet folder, as `ccgs info` "
                     "reads); for an Inria output folder, default: the source_path of its cfg_args");
  auto* masks = command.add_option("--masks", a->masks,
                                   "Folder of masks per image: SAM automatic-mask-generator folders "
                                   "(<image>/metadata.csv + PNGs) or single-channel id PNGs (<image>.png), "
                                   "made from the images as stored (a distorted camera's masks are undistorted "
                                   "with its frames)");
  auto* segmenter =
      command.add_option("--segmenter", a->segmenter,
                         "A segmenter plugin instead of mask files (id, or short name such as rgbd)");
  masks->excludes(segmenter);
  command.add_option("--segmenter-option", a->segmenter_options, "KEY=VALUE option for --segmenter (repeatable)");
  command.add_option("--pointmap", a->pointmap,
                     "Pointmaps for association: auto (the dataset's depth when it has depth, else rendered from "
                     "the field), depth, field, or a pointmap plugin id")
      ->capture_default_str();
  command.add_option("--associator", a->associator, "Associator plugin (id or short name)")->capture_default_str();
  command.add_option("--out", a->out, "Output folder (the result: field.ply, masks/, export/, report.html, ...)")
      ->required();
  command.add_option("--min-share", a->min_share,
                     "A Gaussian takes an object id when at least this share of its blend weight lands on it")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  command.add_option("--min-weight", a->min_weight,
                     "... and when its blend weight over all views (pixels' worth of alpha * T) is at least this")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command.add_option("--w-3d", a->w_3d,
                     "Weight of the segmented point cloud's labels (each Gaussian's nearest P^s points) against the "
                     "views' blend-weight shares in the vote; 0: the views alone")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command.add_option("--device", a->device,
                     "Where the vote (and --refine) runs: cpu, cuda, cuda:N or auto (CUDA when a usable GPU is "
                     "present)")
      ->capture_default_str();
  command.add_flag("--refine", a->refine,
                   "After the vote, refine the identities by a short optimisation of the paper's 2D and 3D "
                   "cross-entropy (L_2d, L_3d against the vote's labels) with geometry and colour frozen, on --device; "
                   "labels = the classifier's argmax");
  command.add_option("--refine-iterations", a->refine_iterations, "Iterations of --refine (one training view each)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  command.add_option("--width", a->width, "Working width (with --height; default: native)")->check(CLI::Range(0, 1 << 15));
  command.add_option("--height", a->height, "Working height")->check(CLI::Range(0, 1 << 15));
  command.add_option("--test-every", a->test_every, "Hold out every n-th frame (0: use every frame)")
      ->check(CLI::Range(0, 1 << 20));
  command.add_option("--export", a->exports, "Export formats (as ccgs export --format), or none")->capture_default_str();
  command.add_flag("--json", a->json, "Print the summary as JSON");
  AddRunOptions(command, a->run);
  return [&global, a]() {
    core::Timer total;
    const core::InterruptScope interrupts;
    CCGS_CHECK_USAGE(!a->masks.empty() || !a->segmenter.empty(),
                     "ccgs segment: give --masks DIR (mask files per image) or --segmenter ID");
    CCGS_CHECK_USAGE((a->width == 0) == (a->height == 0), "ccgs segment: --width and --height go together");
    for (const std::string& kv : a->segmenter_options)
      CCGS_CHECK_USAGE(kv.find('=') != std::string::npos && kv.find('=') > 0,
                       "--segmenter-option: '" << kv << "' is not KEY=VALUE");
    fs::path field(a->field);
    std::string dataset = a->dataset;
    std::error_code error;
    if (fs::is_directory(field, error)) {
      if (dataset.empty()) {
        dataset = InriaSourceOf(field);
        CCGS_CHECK_USAGE(!dataset.empty(), field.string() << ": no cfg_args with a source_path: give --dataset DIR");
      }
      field = InriaFieldOf(field);
    }
    CCGS_CHECK_USAGE(!dataset.empty(), "ccgs segment: --dataset DIR is required (the images the field was trained on)");
    CCGS_CHECK_INPUT(fs::is_regular_file(field, error), field.string() << ": no such file (the field to segment)");
    scene::CheckFieldPlyHeader(field);

    std::string pointmap = a->pointmap;
    if (pointmap == "auto") {
      io::DatasetOptions options;
      options.path = dataset;
      pointmap = io::OpenDataset(options)->Info().has_depth ? "depth" : "field_depth";
    }
    if (pointmap == "field") pointmap = "field_depth";
    pointmap = PluginId(pointmap, "pointmap");

    const pipeline::SceneConfig config = pipeline::ParseSceneConfig(
        SceneConfigText(*a, field.string(), dataset, pointmap, false), "ccgs segment", fs::path());
    const std::string text = SceneConfigText(*a, field.string(), dataset, pointmap, true);
    RunReport report = RunPipeline(config, global, a->run);
    core::WriteStreamAtomically(report.output->path() / "scene.yaml", [&](std::ostream& s) { s << text; }, false);
    report.files.push_back("scene.yaml");
    FinishRun(config, report, total.Seconds(), a->json, a->run);
    if (!a->json) std::printf("outputs in %s (view with: ccgs view %s)\n", config.output.c_str(), config.output.c_str());
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(segment, "segment",
                      "Segment a Gaussian field trained elsewhere (a 3DGS PLY) from masks of its training images",
                      Setup);

}  // namespace ccgs::cli

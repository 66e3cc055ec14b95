#include "framework/pipeline/stage_cache.h"

#include <map>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/log.h"

namespace ccgs::pipeline {
namespace fs = std::filesystem;

namespace {

constexpr const char* kStageNames[] = {"segment", "pointmap", "associate", "optimise"};

std::string OptionsText(const std::optional<StageConfig>& stage) {
  if (!stage) return "(none)";
  std::string text = stage->plugin;
  for (const auto& [key, value] : stage->options) {
    text += " " + key + "=";
    for (std::size_t i = 0; i < value.values.size(); ++i) text += (i ? "," : "") + value.values[i];
    if (value.is_list) text += "[list]";
  }
  return text;
}

template <typename T>
std::string_view BytesOf(const std::vector<T>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)};
}

std::string CameraText(const sdk::Camera& c) {
  std::ostringstream s;
  s.precision(17);
  s << c.width << "x" << c.height << " " << c.fx << " " << c.fy << " " << c.cx << " " << c.cy;
  for (double v : c.cam_to_world) s << " " << v;
  return s.str();
}

}  // namespace

Stage ParseStage(const std::string& name, const std::string& what) {
  for (int i = 0; i < 4; ++i) {
    if (name == kStageNames[i]) return static_cast<Stage>(i);
  }
  CCGS_CHECK_INPUT(false, what << ": unknown stage '" << name << "' (expected segment, pointmap, associate or optimise)");
  return Stage::kSegment;
}

const char* StageName(Stage stage) { return kStageNames[static_cast<int>(stage)]; }

stages::Fingerprint OptimiserInputFingerprint(const SceneConfig& config, std::span<const sdk::Frame> frames) {
  stages::Fingerprint fp;
  fp.Add("stage format", std::to_string(stages::kStageFormatVersion));
  fp.Add("preset", PresetName(config.preset));
  const auto& d = config.dataset;
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(d.path, ec);
  fp.Add("dataset path", ec ? d.path : canonical.string());
  fp.Add("dataset selection", "stride " + std::to_string(d.stride) + ", max_frames " + std::to_string(d.max_frames) +
                                  ", test_every " + std::to_string(d.test_every));
  fp.Add("working resolution", std::to_string(d.width) + "x" + std::to_string(d.height));
  // The frames themselves, as the stages see them: a changed image, depth map or pose is a new input.
  std::string frame_text;
  for (const sdk::Frame& f : frames) {
    frame_text += f.name + " " + CameraText(f.camera) + " rgb " + stages::Fnv1a64Hex(BytesOf(f.rgb.pixels));
    if (!f.depth.empty()) frame_text += " depth " + stages::Fnv1a64Hex(BytesOf(f.depth.pixels));
    frame_text += "\n";
  }
  fp.Add("training frames", std::to_string(frames.size()) + " frames, " + stages::Fnv1a64Hex(frame_text));
  fp.Add("segmenter", OptionsText(config.segmenter));
  fp.Add("pointmap", OptionsText(config.pointmap));
  fp.Add("associator", OptionsText(config.associator));
  return fp;
}

void StoreOptimiserInput(const fs::path& stages_dir, const SceneConfig& config, std::span<const sdk::Frame> frames,
                         std::span<const sdk::Frame> held_out, const sdk::AssociationResult& association,
                         const stages::Fingerprint& fingerprint) {
  stages::OptimiserInput in;
  in.fingerprint = fingerprint.Hex();
  in.fingerprint_parts = fingerprint.parts();
  in.frames.assign(frames.begin(), frames.end());
  in.masks = association.masks;
  in.cloud = association.cloud;
  for (const sdk::Frame& f : held_out) {
    sdk::Frame view;
    view.index = f.index;
    view.name = f.name;
    view.camera = f.camera;
    view.rgb = f.rgb;
    in.held_out.push_back(std::move(view));
  }
  if (config.optimizer) {
    in.optimiser_plugin = config.optimizer->plugin;
    for (const auto& [key, value] : config.optimizer->options) {
      for (const std::string& v : value.values) in.optimiser_options.emplace_back(key, v);
    }
  }
  stages::WriteOptimiserInput(stages_dir, in);
}

sdk::AssociationResult ReuseAssociation(const fs::path& output, const stages::Fingerprint& fingerprint) {
  const fs::path dir = output / stages::kStagesFolder;
  const fs::path manifest = dir / stages::kOptimiserInputManifest;
  const std::string stored = stages::StoredFingerprint(dir);
  CCGS_CHECK_INPUT(!stored.empty(), manifest.string() << ": no complete stage folder to start from (run without "
                                                         "--from first, or the output was written by an older ccgs)");
  stages::OptimiserInput in = stages::ReadOptimiserInput(dir);
  if (in.fingerprint != fingerprint.Hex()) {
    std::map<std::string, std::string> before(in.fingerprint_parts.begin(), in.fingerprint_parts.end());
    std::string changes;
    for (const auto& [key, now] : fingerprint.parts()) {
      const auto it = before.find(key);
      if (it == before.end()) {
        changes += "\n  " + key + ": not recorded in the stage folder";
      } else if (it->second != now) {
        changes += "\n  " + key + ": was '" + it->second + "', now '" + now + "'";
      }
    }
    CCGS_CHECK_INPUT(false, manifest.string() << ": the stages before the optimiser were run with other inputs, so "
                                                 "they cannot be reused (run without --from):"
                                              << (changes.empty() ? std::string("\n  (fingerprint differs)") : changes));
  }
  sdk::AssociationResult a;
  a.masks = std::move(in.masks);
  a.cloud = std::move(in.cloud);
  a.summary.brief = "reused from " + dir.string() + " (fingerprint " + in.fingerprint + ")";
  a.summary.figures = {{"frames", double(a.masks.size())}, {"points", double(a.cloud.size())}};
  return a;
}

}  // namespace ccgs::pipeline

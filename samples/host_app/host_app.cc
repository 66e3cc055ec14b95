// A host application built against an installed ccgs alone (find_package(ccgs), targets ccgs::run
// and ccgs::host), in two modes:
//   ccgs_sample_host_app run OUT_DIR [key=value ...]
//     the full pipeline: generates a small room, builds the scene config in code, runs every stage
//     through the installed plugins with its own progress callback and gets the same result folder
//     as `ccgs run` on that config (masks, segmented cloud, field, per-object GLB, summary.json,
//     report.html), written as one transaction. key=value pairs are optimiser options (e.g.
//     iterations=200). The plugins come from the installation's plugin folder and CCGS_PLUGIN_PATH
//     (plugin::DefaultSearchPath). A bad option is refused before any stage runs (ccgs::InputError
//     naming the key); a stage's failure is a ccgs::Error naming the stage and plugin.
//   ccgs_sample_host_app segment PLUGIN_DIR [SEGMENTER_ID [key=value ...]]
//     one stage: loads the plugins of a folder, creates a segmenter with options from the command
//     line, runs it on a synthetic frame and prints what it found. PluginHost never throws for a
//     bad plugin file: it skips or refuses it with a logged line (host.diagnostics()). Create*
//     throws ccgs::InputError for an unknown id or a bad option and ccgs::Error when the plugin's
//     factory fails; a stage call returns a Status instead of throwing.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>

#include "ccgs/framework/core/interrupt.h"
#include "ccgs/framework/pipeline/presets.h"
#include "ccgs/framework/pipeline/scene_config.h"
#include "ccgs/framework/plugin/plugin_host.h"
#include "ccgs/framework/plugin/search_path.h"
#include "ccgs/framework/run/generate_dataset.h"
#include "ccgs/framework/run/run.h"

namespace {

// The scene config a file would give, built in code: generated room in, every stage, GLB per object.
ccgs::pipeline::SceneConfig MakeConfig(const std::filesystem::path& out) {
  ccgs::pipeline::SceneConfig config;
  config.source = out / "host_app (config built in code)";
  config.dataset.path = (out / "scene").string();
  config.dataset.test_every = 4;
  config.output = (out / "result").string();
  config.segmenter = ccgs::pipeline::StageConfig{"org.ccgs.segmenter.noisy_gt", {{"gt_dir", {(out / "scene").string()}}}};
  config.pointmap = ccgs::pipeline::StageConfig{"org.ccgs.pointmap.depth", {}};
  config.associator = ccgs::pipeline::StageConfig{"org.ccgs.associator.pointmap", {}};
  config.optimizer = ccgs::pipeline::StageConfig{"org.ccgs.optimizer.ccgs", {{"device", {"cpu"}}, {"iterations", {"150"}}}};
  config.exports = ccgs::pipeline::ExportConfig{{"glb"}, /*per_object=*/true};
  ccgs::pipeline::ApplyPreset(config.preset, &config);  // what loading a file does: the preset's options
  return config;
}

// `run OUT_DIR [key=value ...]`: the whole pipeline on a generated room, as `ccgs run` does it.
int RunRoom(int argc, char** argv) {
  try {
    const ccgs::core::InterruptScope interrupts;  // Ctrl-C stops the current stage; nothing is committed
    const std::filesystem::path out = argv[0];
    ccgs::synth::GenerateOptions room;
    room.frames = 16;
    room.width = 96;
    room.height = 72;
    const ccgs::synth::GenerateSummary generated = ccgs::run::GenerateDataset(room, out / "scene");
    std::printf("generated %d frames, %d objects\n", generated.frames, generated.objects);

    ccgs::pipeline::SceneConfig config = MakeConfig(out);
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      const auto eq = arg.find('=');
      if (eq == std::string::npos) {
        std::fprintf(stderr, "%s: expected key=value\n", argv[i]);
        return 2;
      }
      config.optimizer->options[arg.substr(0, eq)] = {arg.substr(eq + 1)};
    }
    config.Check();

    const auto host = ccgs::plugin::LoadPlugins(ccgs::plugin::DefaultSearchPath());
    std::string last_stage;
    const auto progress = [&](const ccgs::sdk::ProgressEvent& event) {
      if (event.step != last_stage) std::printf("stage %s\n", event.step.c_str());
      last_stage = event.step;
      return true;  // false would stop the stage early with what it has
    };
    const ccgs::run::RunSummary summary = ccgs::run::RunScene(config, *host, progress);
    for (const auto& step : summary.steps) {
      std::printf("%-9s %7.2f s  %s\n", step.stage.c_str(), step.seconds, step.summary.brief.c_str());
    }
    std::printf("result in %s\n", summary.output.string().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

// `segment PLUGIN_DIR [SEGMENTER_ID [key=value ...]]`: one stage through the plugin host alone.
int SegmentOne(int argc, char** argv) {
  try {
    ccgs::plugin::PluginHost host;  // the host library's own ABI facts
    host.ScanFolders({argv[0]});
    std::string id = argc > 1 ? argv[1] : "";
    for (const auto& p : host.plugins()) {
      std::printf("found %-10s %s %s\n", p.kind.c_str(), p.id.c_str(), p.version.c_str());
      for (const auto& option : p.options) std::printf("    %s\n", option.HelpLine().c_str());
      if (id.empty() && p.kind == "segmenter") id = p.id;
    }
    if (id.empty()) {
      std::fprintf(stderr, "no segmenter plugin in %s\n", argv[0]);
      return 1;
    }
    ccgs::plugin::OptionMap options;
    for (int i = 2; i < argc; ++i) {
      const std::string arg = argv[i];
      const auto eq = arg.find('=');
      if (eq == std::string::npos) {
        std::fprintf(stderr, "%s: expected key=value\n", argv[i]);
        return 2;
      }
      options[arg.substr(0, eq)] = arg.substr(eq + 1);
    }
    auto segmenter = host.CreateSegmenter(id, options);

    // A 64x48 frame: dark background with a bright square in the middle.
    ccgs::sdk::Frame frame;
    frame.index = 0;
    frame.name = "square";
    frame.camera = {64, 48, 50, 50, 31.5, 23.5};
    frame.rgb = ccgs::sdk::ImageRgb8(64, 48, 3, 20);
    for (int y = 16; y < 32; ++y)
      for (int x = 24; x < 40; ++x)
        for (int c = 0; c < 3; ++c) frame.rgb.at(x, y)[c] = 230;

    ccgs::sdk::MaskSet masks;
    const ccgs::sdk::Status status = segmenter->Segment(frame, &masks);
    if (!status.ok()) {
      std::fprintf(stderr, "%s failed: %s\n", id.c_str(), status.message().c_str());
      return 1;
    }
    std::printf("%s found %zu masks in frame '%s'\n", id.c_str(), masks.masks.size(), frame.name.c_str());
    for (const auto& m : masks.masks) std::printf("  id %d: %lld pixels, score %.2f\n", m.id, (long long)m.area, m.score);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string_view mode = argc > 1 ? argv[1] : "";
  if (mode == "run" && argc > 2) return RunRoom(argc - 2, argv + 2);
  if (mode == "segment" && argc > 2) return SegmentOne(argc - 2, argv + 2);
  std::fprintf(stderr, "usage: %s run OUT_DIR [key=value ...]\n       %s segment PLUGIN_DIR [SEGMENTER_ID [key=value ...]]\n",
               argv[0], argv[0]);
  return 2;
}

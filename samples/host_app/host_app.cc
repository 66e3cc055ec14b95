// A minimal host application: load plugins from a folder through the installed host library
// (find_package(ccgs), target ccgs::host), create one segmenter with options from the command
// line, run it on a synthetic frame and print what it found.
//   ccgs_sample_host_app PLUGIN_DIR [SEGMENTER_ID [key=value ...]]
// PluginHost never throws for a bad plugin file: it skips or refuses it with a logged line (see
// host.diagnostics()). Create* throws ccgs::InputError for an unknown id or a bad option (checked
// against the plugin's option table before the plugin is called) and ccgs::Error when the
// plugin's factory fails; a stage call returns a Status instead of throwing.
#include <cstdio>
#include <exception>
#include <string>

#include "framework/plugin/plugin_host.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s PLUGIN_DIR [SEGMENTER_ID [key=value ...]]\n", argv[0]);
    return 2;
  }
  try {
    ccgs::plugin::PluginHost host;
    host.ScanFolders({argv[1]});
    std::string id = argc > 2 ? argv[2] : "";
    for (const auto& p : host.plugins()) {
      std::printf("found %-10s %s %s\n", p.kind.c_str(), p.id.c_str(), p.version.c_str());
      for (const auto& option : p.options) std::printf("    %s\n", option.HelpLine().c_str());
      if (id.empty() && p.kind == "segmenter") id = p.id;
    }
    if (id.empty()) {
      std::fprintf(stderr, "no segmenter plugin in %s\n", argv[1]);
      return 1;
    }
    ccgs::plugin::OptionMap options;
    for (int i = 3; i < argc; ++i) {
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

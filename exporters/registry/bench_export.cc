// bench_export: time and peak memory of exporting a synthetic field (default 1M Gaussians, SH
// degree 3, 20 objects) to every format but per-object meshes, on one thread.
//   bench_export [--gaussians N] [--objects K] [--per-object] [--formats ply,glb,...] [--out DIR]
//                [--threads T] [--keep] [--json]
// Peak memory is the process's resident high-water mark, reset (Linux /proc/self/clear_refs)
// after the field is built, so it measures the export with the field resident.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <ctime>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "exporters/registry/registry.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/scene/field_from_point_cloud.h"

namespace {

std::int64_t StatusBytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::stoll(line.substr(std::strlen(key))) * 1024;  // "VmHWM:  123 kB"
  }
  return 0;
}

bool ResetPeak() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  return static_cast<bool>(out);
}

std::size_t FieldBytes(const ccgs::sdk::GaussianField& f) {
  return sizeof(float) * (f.means.size() + f.log_scales.size() + f.rotations.size() + f.opacity_logits.size() +
                          f.sh.size() + f.identity.size() + f.classifier_weights.size() + f.classifier_bias.size()) +
         sizeof(ccgs::sdk::label_t) * (f.labels.size() + f.class_labels.size());
}

std::uintmax_t FolderBytes(const std::filesystem::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.is_regular_file()) total += e.file_size();
  }
  return total;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Benchmark: export a synthetic Gaussian field to every format");
  std::size_t gaussians = 1000000;
  int objects = 20, threads = 1;
  bool per_object = false, keep = false, json = false;
  std::string formats = "ply,glb,cloud,pcd", out;
  app.add_option("--gaussians", gaussians, "Gaussians in the field")->capture_default_str();
  app.add_option("--objects", objects, "Objects in the field")->capture_default_str();
  app.add_option("--formats", formats, "Formats to export")->capture_default_str();
  app.add_flag("--per-object", per_object, "Also one file per object");
  app.add_option("--threads", threads, "Worker threads (the target is for one)")->capture_default_str();
  app.add_option("--out", out, "Output folder (default: a temporary folder, removed afterwards)");
  app.add_flag("--keep", keep, "Keep the output folder");
  app.add_flag("--json", json, "Print the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    ccgs::core::SetThreadCount(threads);
    const std::filesystem::path dir =
        out.empty() ? std::filesystem::temp_directory_path() / ("ccgs_bench_export_" + std::to_string(::getpid())) : std::filesystem::path(out);
    ccgs::scene::RandomFieldOptions o;
    o.gaussians = gaussians;
    o.objects = objects;
    o.sh_degree = 3;
    ccgs::scene::SceneGraph scene(ccgs::scene::RandomField(o));
    const std::size_t field_bytes = FieldBytes(scene.field());
    const std::int64_t rss_before = StatusBytes("VmRSS:");
    const bool reset = ResetPeak();
    ccgs::exporters::ExportOptions options;
    options.out_dir = dir;
    options.per_object = per_object;
    std::vector<std::string> list;
    for (std::size_t b = 0, e; b <= formats.size(); b = e + 1) {
      e = formats.find(',', b);
      if (e == std::string::npos) e = formats.size();
      if (e > b) list.push_back(formats.substr(b, e - b));
    }
    const std::clock_t cpu_start = std::clock();
    const ccgs::core::Timer timer;
    const auto summary = ccgs::exporters::ExportScene(scene, list, options);
    const double seconds = timer.Seconds();
    const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    const std::int64_t peak = reset ? StatusBytes("VmHWM:") : ccgs::core::PeakMemoryBytes();
    const std::uintmax_t written = FolderBytes(dir);
    if (!keep) std::filesystem::remove_all(dir);
    const double ratio = static_cast<double>(peak) / static_cast<double>(field_bytes);
    nlohmann::json figures = {{"gaussians", gaussians},
                              {"objects", objects},
                              {"per_object", per_object},
                              {"threads", threads},
                              {"formats", list},
                              {"files", summary.files.size()},
                              {"bytes_written", written},
                              {"seconds", seconds},
                              {"cpu_seconds", cpu_seconds},
                              {"field_bytes", field_bytes},
                              {"rss_before_export_bytes", rss_before},
                              {"peak_rss_bytes", peak},
                              {"peak_over_field", ratio},
                              {"peak_reset", reset},
                              {"target_seconds", 3.0},
                              {"target_peak_over_field", 2.0},
                              {"meets_time", seconds <= 3.0},
                              {"meets_memory", ratio <= 2.0}};
    for (const auto& [name, s] : summary.seconds) figures["seconds_" + name] = s;
    if (json) {
      std::printf("%s\n", figures.dump(2).c_str());
    } else {
      std::printf("exported %zu Gaussians to %zu files (%.1f MB) in %.3f s (%.3f s CPU); peak RSS %.1f MB = %.2fx the field (%.1f MB)\n",
                  gaussians, summary.files.size(), written / 1e6, seconds, cpu_seconds, peak / 1e6, ratio, field_bytes / 1e6);
      for (const auto& [name, s] : summary.seconds) std::printf("  %-6s %.3f s\n", name.c_str(), s);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_export: %s\n", e.what());
    return 1;
  }
}

// bench_export: time and peak memory of exporting a synthetic field (default 1M Gaussians, SH
// degree 3, 20 objects) to every format but per-object meshes, on one thread; each format's time,
// and SOG's WebP encoding separately (it is inside "sog").
//   bench_export [--gaussians N] [--objects K] [--per-object] [--formats ply,glb,...] [--out DIR]
//                [--threads T] [--keep] [--json]
// Peak memory is the process's resident high-water mark, reset (Linux /proc/self/clear_refs)
// after the field is built, so it measures the export with the field resident.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "exporters/registry/registry.h"
#include "exporters/sog/sog_exporter.h"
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
  std::string formats = "ply,glb,cloud,pcd,spz,sog", out;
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
    // One format at a time, so each has its own wall and CPU time (on a busy machine the CPU time
    // is the figure to compare with the target).
    struct FormatTime {
      std::string name;
      double seconds, cpu_seconds;
    };
    std::vector<FormatTime> times;
    std::size_t files = 0;
    double seconds = 0, cpu_seconds = 0;
    for (const std::string& format : list) {
      const std::clock_t cpu_start = std::clock();
      const ccgs::core::Timer timer;
      files += ccgs::exporters::ExportScene(scene, {format}, options).files.size();
      times.push_back({format, timer.Seconds(), static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC});
      seconds += times.back().seconds;
      cpu_seconds += times.back().cpu_seconds;
    }
    const std::int64_t peak = reset ? StatusBytes("VmHWM:") : ccgs::core::PeakMemoryBytes();
    const std::uintmax_t written = FolderBytes(dir);
    if (!keep) std::filesystem::remove_all(dir);
    const double ratio = static_cast<double>(peak) / static_cast<double>(field_bytes);
    nlohmann::json figures = {{"gaussians", gaussians},
                              {"objects", objects},
                              {"per_object", per_object},
                              {"threads", threads},
                              {"formats", list},
                              {"files", files},
                              {"bytes_written", written},
                              {"seconds", seconds},
                              {"cpu_seconds", cpu_seconds},
                              {"field_bytes", field_bytes},
                              {"rss_before_export_bytes", rss_before},
                              {"peak_rss_bytes", peak},
                              {"peak_over_field", ratio},
                              {"peak_reset", reset},
                              {"target_seconds_per_format", 3.0},
                              {"target_peak_over_field", 2.0},
                              {"meets_memory", ratio <= 2.0}};
    bool meets_time = true;
    for (const FormatTime& t : times) {
      figures["seconds_" + t.name] = t.seconds;
      figures["cpu_seconds_" + t.name] = t.cpu_seconds;
      meets_time = meets_time && std::min(t.seconds, t.cpu_seconds) <= 3.0;
    }
    figures["meets_time"] = meets_time;
    figures["seconds_sog_webp"] = ccgs::exporters::SogWebpSeconds();
    if (json) {
      std::printf("%s\n", figures.dump(2).c_str());
    } else {
      std::printf("exported %zu Gaussians to %zu files (%.1f MB) in %.3f s (%.3f s CPU); peak RSS %.1f MB = %.2fx the field (%.1f MB)\n",
                  gaussians, files, written / 1e6, seconds, cpu_seconds, peak / 1e6, ratio, field_bytes / 1e6);
      for (const FormatTime& t : times) std::printf("  %-6s %.3f s (%.3f s CPU)\n", t.name.c_str(), t.seconds, t.cpu_seconds);
      if (std::find(list.begin(), list.end(), "sog") != list.end()) {
        std::printf("  (sog: %.3f s of it WebP encoding)\n", ccgs::exporters::SogWebpSeconds());
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_export: %s\n", e.what());
    return 1;
  }
}

// bench_render: time per forward + backward iteration of the rasteriser for Gaussian counts x
// resolutions on a given number of threads, with peak memory. Scenes are random Gaussians spread
// through the view frustum (depth 1..6) whose screen footprints shrink as the count grows, as in
// trained scenes (about four Gaussians per pixel within one sigma at 640x480). Colour uses SH
// degree 3, and the 16-d identity features, depth and alpha are rendered and differentiated too.
//
//   bench_render [--json] [--threads 2] [--iterations 3] [--counts 10000,100000,300000]
//                [--resolutions 160x120,320x240,640x480] [--features 16] [--sh-degree 3]
//                [--device cpu|cuda]
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "framework/core/check.h"
#include "framework/core/device.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/render/random_scene.h"
#include "framework/render/rasterizer.h"

using namespace ccgs;
using namespace ccgs::render;

namespace {

struct Args {
  bool json = false;
  int threads = 2;
  int iterations = 3;
  std::vector<long> counts = {10000, 100000, 300000};
  std::vector<std::pair<int, int>> resolutions = {{160, 120}, {320, 240}, {640, 480}};
  int features = 16;
  int sh_degree = 3;
  std::string device = "cpu";
};

[[noreturn]] void Usage(const std::string& problem) {
  std::cerr << "bench_render: " << problem
            << "\nusage: bench_render [--json] [--threads N] [--iterations N] [--counts a,b,..]"
               " [--resolutions WxH,..] [--features D] [--sh-degree 0..3] [--device cpu|cuda]\n";
  std::exit(2);
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) parts.push_back(item);
  return parts;
}

long ParseInt(const std::string& s, const std::string& flag) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < 0) Usage(flag + ": '" + s + "' is not a non-negative integer");
  return v;
}

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(f + " needs a value");
      return argv[++i];
    };
    if (f == "--json") {
      a.json = true;
    } else if (f == "--threads") {
      a.threads = static_cast<int>(ParseInt(value(), f));
    } else if (f == "--iterations") {
      a.iterations = std::max(1, static_cast<int>(ParseInt(value(), f)));
    } else if (f == "--counts") {
      a.counts.clear();
      for (const auto& c : Split(value())) a.counts.push_back(ParseInt(c, f));
    } else if (f == "--resolutions") {
      a.resolutions.clear();
      for (const auto& r : Split(value())) {
        const auto x = r.find('x');
        if (x == std::string::npos) Usage(f + ": '" + r + "' is not WxH");
        a.resolutions.push_back({static_cast<int>(ParseInt(r.substr(0, x), f)), static_cast<int>(ParseInt(r.substr(x + 1), f))});
      }
    } else if (f == "--features") {
      a.features = static_cast<int>(ParseInt(value(), f));
    } else if (f == "--sh-degree") {
      a.sh_degree = static_cast<int>(ParseInt(value(), f));
      if (a.sh_degree > 3) Usage("--sh-degree must be 0..3");
    } else if (f == "--device") {
      a.device = value();
    } else {
      Usage("unknown argument '" + f + "'");
    }
  }
  if (a.threads < 1) Usage("--threads must be >= 1");
  return a;
}

RenderCamera CameraAt(int width, int height) {
  sdk::Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = 0.9 * width;  // about 58 degrees horizontal field of view
  cam.cx = 0.5 * (width - 1);
  cam.cy = 0.5 * (height - 1);
  return RenderCamera::FromSdk(cam);
}

// A device copy of a host vector (or the host vector itself on the CPU).
struct DeviceCopy {
  DeviceArray<float> array;
  DeviceCopy(core::Device device, const std::vector<float>& host) : array(device) { array.CopyFromHost(host); }
  float* data() { return array.data(); }
};

struct Result {
  long count = 0;
  int width = 0, height = 0;
  double forward_ms = 0, backward_ms = 0, total_ms = 0;
  double cpu_ms = 0;  // process CPU time per iteration (all threads): wall time on an idle machine x threads
  long long intersections = 0;
  double state_mb = 0, working_mb = 0, peak_rss_mb = 0;
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  try {
    core::SetThreadCount(args.threads);
    const core::Device device = core::ResolveDevice(args.device);
    std::vector<Result> results;
    for (const long n : args.counts) {
      // One world-space scene per count, generated for the largest resolution.
      const auto [wmax, hmax] = *std::max_element(args.resolutions.begin(), args.resolutions.end());
      const double pixel_sigma = std::sqrt(double(wmax) * hmax * 4.0 / (double(std::max(1L, n)) * M_PI));
      const SceneBuffers<float> scene =
          RandomScene<float>(CameraAt(wmax, hmax), n, args.sh_degree, args.features, 1234, 1.0, 6.0, pixel_sigma);
      DeviceCopy means(device, scene.means), log_scales(device, scene.log_scales), quats(device, scene.quats),
          opacity(device, scene.opacity_logits), sh(device, scene.sh), features(device, scene.features);
      GaussianParams params = scene.View();
      params.means = means.data();
      params.log_scales = log_scales.data();
      params.quats = quats.data();
      params.opacity_logits = opacity.data();
      params.sh = sh.data();
      params.features = args.features > 0 ? features.data() : nullptr;
      const std::size_t un = static_cast<std::size_t>(n);
      DeviceArray<float> v_means(device), v_log_scales(device), v_quats(device), v_opacity(device), v_sh(device),
          v_features(device), v_means2d(device);
      v_means.Resize(un * 3);
      v_log_scales.Resize(un * 3);
      v_quats.Resize(un * 4);
      v_opacity.Resize(un);
      v_sh.Resize(un * scene.sh_coefficients * 3);
      v_features.Resize(un * args.features);
      v_means2d.Resize(un * 2);
      for (const auto& [w, h] : args.resolutions) {
        const RenderCamera camera = CameraAt(w, h);
        const std::size_t px = static_cast<std::size_t>(w) * h;
        DeviceArray<float> color(device), feat(device), depth(device), alpha(device);
        color.Resize(px * 3);
        feat.Resize(px * args.features);
        depth.Resize(px);
        alpha.Resize(px);
        // Output gradients: a fixed pattern, like an L1 loss's signs.
        std::vector<float> host(px * std::max(3, args.features));
        for (std::size_t i = 0; i < host.size(); ++i) host[i] = (i * 2654435761u % 7) / 7.0f - 0.43f;
        DeviceCopy g_color(device, std::vector<float>(host.begin(), host.begin() + px * 3));
        DeviceCopy g_feat(device, std::vector<float>(host.begin(), host.begin() + px * args.features));
        DeviceCopy g_depth(device, std::vector<float>(host.begin(), host.begin() + px));
        DeviceCopy g_alpha(device, std::vector<float>(host.begin() + px, host.begin() + 2 * px));
        ForwardState state;
        const RenderOutputs outputs{color.data(), args.features > 0 ? feat.data() : nullptr, depth.data(), alpha.data()};
        const OutputGradients og{g_color.data(), args.features > 0 ? g_feat.data() : nullptr, g_depth.data(),
                                 g_alpha.data()};
        const GaussianGradients grads{v_means.data(), v_log_scales.data(), v_quats.data(), v_opacity.data(),
                                      v_sh.data(),    args.features > 0 ? v_features.data() : nullptr,
                                      v_means2d.data()};
        std::vector<double> fwd, bwd, cpu;
        for (int it = 0; it <= args.iterations; ++it) {  // iteration 0 warms up (allocations, caches)
          const std::clock_t c0 = std::clock();
          core::Timer t;
          Forward(device, camera, params, RenderOptions{}, outputs, &state);
          SynchronizeDevice(device);  // kernels are asynchronous: wait before reading the clock
          const double f = t.Milliseconds();
          t.Restart();
          Backward(params, state, og, grads);
          SynchronizeDevice(device);
          const double b = t.Milliseconds();
          if (it > 0) {
            fwd.push_back(f);
            bwd.push_back(b);
            cpu.push_back(1e3 * double(std::clock() - c0) / CLOCKS_PER_SEC);
          }
        }
        Result r;
        r.count = n;
        r.width = w;
        r.height = h;
        r.forward_ms = Median(fwd);
        r.backward_ms = Median(bwd);
        r.total_ms = r.forward_ms + r.backward_ms;
        r.cpu_ms = Median(cpu);
        r.intersections = state.intersection_count;
        r.state_mb = state.bytes() / 1048576.0;
        const double gaussian_floats = double(n) * (3 + 3 + 4 + 1 + scene.sh_coefficients * 3 + args.features) * 2 + n * 2.0;
        const double image_floats = double(px) * (3 + args.features + 2) * 2;
        r.working_mb = r.state_mb + (gaussian_floats + image_floats) * 4 / 1048576.0;
        r.peak_rss_mb = core::PeakMemoryBytes() / 1048576.0;
        results.push_back(r);
        if (!args.json) {
          std::printf("%7ld Gaussians %4dx%-4d  forward %9.2f ms  backward %9.2f ms  total %9.2f ms  "
                      "cpu %9.2f ms  intersections %9lld  state %7.1f MB  peak RSS %7.1f MB\n",
                      n, w, h, r.forward_ms, r.backward_ms, r.total_ms, r.cpu_ms, r.intersections, r.state_mb,
                      r.peak_rss_mb);
          std::fflush(stdout);
        }
      }
    }
    if (args.json) {
      std::printf("{\n  \"benchmark\": \"render\",\n  \"device\": \"%s\",\n  \"threads\": %d,\n  \"iterations\": %d,\n"
                  "  \"sh_degree\": %d,\n  \"features\": %d,\n  \"peak_rss_mb\": %.1f,\n  \"results\": [\n",
                  device.ToString().c_str(), args.threads, args.iterations, args.sh_degree, args.features,
                  core::PeakMemoryBytes() / 1048576.0);
      for (std::size_t i = 0; i < results.size(); ++i) {
        const Result& r = results[i];
        std::printf("    {\"gaussians\": %ld, \"width\": %d, \"height\": %d, \"forward_ms\": %.3f, \"backward_ms\": %.3f, "
                    "\"iteration_ms\": %.3f, \"cpu_ms\": %.3f, \"intersections\": %lld, \"state_mb\": %.2f, \"working_mb\": %.2f, "
                    "\"peak_rss_mb\": %.1f}%s\n",
                    r.count, r.width, r.height, r.forward_ms, r.backward_ms, r.total_ms, r.cpu_ms, r.intersections, r.state_mb,
                    r.working_mb, r.peak_rss_mb, i + 1 < results.size() ? "," : "");
      }
      std::printf("  ]\n}\n");
    }
  } catch (const InputError& e) {
    std::cerr << "bench_render: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "bench_render: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

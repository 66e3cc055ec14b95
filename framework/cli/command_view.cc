// `ccgs view RESULT_DIR | FIELD [--port N] [--host ADDR] [--background V|R,G,B] [--open]`: serves a local web viewer of the
// segmented field (framework/viewer) until Ctrl-C.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/core/interrupt.h"
#include "framework/viewer/viewer_server.h"

namespace ccgs::cli {
namespace {

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  struct Args {
    std::string input, dataset, save, host = "127.0.0.1", assets, up, background = "0";
    int port = 8765;
    bool open = false;
    float point_scale = 0.01f;
  };
  auto args = std::make_shared<Args>();
  command.add_option("INPUT", args->input, "Result folder of `ccgs run` / `ccgs demo`, or a field PLY")->required();
  command.add_option("--port", args->port, "Port to listen on (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  command.add_option("--host", args->host,
                     "Address to bind; anything but 127.0.0.1 makes the viewer reachable from other machines")
      ->capture_default_str();
  command.add_option("--dataset", args->dataset,
                     "Dataset whose camera poses are the viewpoints (default: the one the run's summary.json names)");
  command.add_option("--save", args->save, "Where Save writes the edited field (default: <field>_edited.ply)");
  command.add_option("--point-scale", args->point_scale, "Gaussian size when INPUT is a point cloud")->capture_default_str();
  command.add_option("--assets", args->assets, "Folder of the viewer page and renderer (default: the installed one)");
  command.add_option("--up", args->up,
                     "World up axis in the field's coordinates: +x, -x, +y, -y, +z, -z or x,y,z (default: the "
                     "field sidecar's, recorded by the run; else -y)");
  command.add_option("--background", args->background,
                     "The colour behind the field: a grey level or R,G,B in [0, 1], best the one it was trained "
                     "over (e.g. 1 for a field trained over white)")
      ->capture_default_str();
  command.add_flag("--open", args->open, "Open the page in the default browser (xdg-open)");
  return [&global, args]() {
    viewer::ViewerSceneOptions scene_options;
    scene_options.input = args->input;
    scene_options.dataset = args->dataset;
    scene_options.save_path = args->save;
    scene_options.point_scale = args->point_scale;
    if (!args->up.empty()) scene_options.up = ParseUpOption(args->up);
    scene_options.background = ParseBackground(args->background);
    viewer::ViewerScene scene(scene_options);
    viewer::ViewerServerOptions server_options;
    server_options.host = args->host;
    server_options.port = args->port;
    server_options.assets = args->assets.empty() ? viewer::ViewerAssetsDir() : std::filesystem::path(args->assets);
    viewer::ViewerServer server(scene, server_options);
    const auto description = scene.Describe();
    // The URL carries the token: it is what lets the page save edits. Printed even with --quiet.
    std::printf("ccgs view: %s (%zu Gaussians, %zu objects, %zu viewpoints)\n", server.url().c_str(),
                description["gaussians"].get<std::size_t>(), description["objects"].size(),
                description["cameras"].size());
    std::printf("ccgs view: edits need the token %s; Ctrl-C stops\n", server.token().c_str());
    std::fflush(stdout);
    if (args->open) {
      const std::string open = "xdg-open '" + server.url() + "' >/dev/null 2>&1 &";
      if (std::system(open.c_str()) != 0) std::fprintf(stderr, "ccgs view: could not start a browser; open the URL above\n");
    }
    // Ctrl-C or SIGTERM stops the server cleanly (edits are saved only by Save, so nothing is lost).
    const core::InterruptScope interrupts;
    std::atomic<bool> serving{true};
    std::thread watcher([&] {
      // Asks again until Run returns, in case the signal came before the server was listening.
      while (serving) {
        if (core::InterruptSignal()) server.Stop();
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
    server.Run();
    serving = false;
    watcher.join();
    // Stopped by a signal: the exit status says so (130 for SIGINT, 143 for SIGTERM), as for
    // every other command.
    if (const int signal = core::InterruptSignal()) {
      std::printf("ccgs view: stopped by %s\n", core::SignalName(signal));
      return 128 + signal;
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(view, "view", "Serve a local web viewer of a segmented field", Setup);

}  // namespace ccgs::cli

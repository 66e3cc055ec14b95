// The HTTP server behind `ccgs view`: serves the viewer page, the renderer it runs on, the scene
// (as JSON and field chunks) and the files of the result folder, and takes the page's edits.
//
// Security, because a local server is reachable by every page the user's browser opens:
//   - binds 127.0.0.1 unless told otherwise, and then answers only requests whose Host header
//     names that address or localhost (a DNS-rebinding page sends its own host name);
//   - serves only files under the result folder and the viewer's own assets: a path that would
//     leave them (.., an absolute path, a link pointing out) is refused with 403;
//   - every state-changing request (POST) must carry the per-run token (header X-Ccgs-Token),
//     which is printed to the terminal with the URL and handed to the page in that URL.
//
//   viewer::ViewerScene scene({.input = "out/room"});
//   viewer::ViewerServer server(scene, {.port = 8765, .assets = ViewerAssetsDir()});  // binds now
//   std::printf("%s\n", server.url().c_str());
//   server.Run();  // until Stop() (from another thread or a signal handler)
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "framework/viewer/viewer_scene.h"

namespace ccgs::viewer {

struct ViewerServerOptions {
  std::string host = "127.0.0.1";  // the address to bind
  int port = 8765;                 // 0: any free port
  std::filesystem::path assets;    // the folder holding index.html, app/ and vendor/
  std::string token;               // empty: a fresh random one
};

// `relative` (a URL path below a served folder, already percent-decoded) as a file inside `root`;
// nullopt when it names something outside it (.. components, an absolute path, a symbolic link
// leading out) or does not exist.
std::optional<std::filesystem::path> ResolveInside(const std::filesystem::path& root, const std::string& relative);

// 128 random bits as 32 hex digits.
std::string NewToken();

// The viewer assets of the running executable: <bin>/../share/ccgs/viewer (the same relative
// layout in the build tree and in an install).
std::filesystem::path ViewerAssetsDir();

class ViewerServer {
 public:
  // Binds the port. Throws ccgs::InputError naming the address and port when it is taken (or
  // cannot be bound), and when the assets folder lacks the page or the renderer.
  ViewerServer(ViewerScene& scene, ViewerServerOptions options);
  ~ViewerServer();

  int port() const;
  const std::string& token() const;
  // http://host:port/?token=...
  std::string url() const;

  // Answers requests until Stop() is called.
  void Run();
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ccgs::viewer

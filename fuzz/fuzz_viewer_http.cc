// The viewer's HTTP handling: each input is the bytes of one connection (request line, headers,
// body), sent to a running `ccgs view` server on a loopback port; the server must answer or close
// the connection, never crash, hang or leak. The token is fixed, so inputs can reach the edit and
// save handlers (seeds in fuzz/corpus/fuzz_viewer_http/ carry it).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <thread>

#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"
#include "framework/viewer/viewer_server.h"
#include "fuzz/fuzz_input.h"

namespace {
using namespace ccgs;
namespace fs = std::filesystem;

struct Server {
  std::unique_ptr<viewer::ViewerScene> scene;
  std::unique_ptr<viewer::ViewerServer> server;
  std::thread thread;
};

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

Server& Running() {
  static Server* s = [] {
    const fs::path dir = fuzz::WorkDir() / "viewer";
    scene::RandomFieldOptions o;
    o.gaussians = 200;
    o.objects = 3;
    fs::create_directories(dir / "result");
    scene::WriteFieldPly(dir / "result" / "field.ply", scene::RandomField(o));
    WriteText(dir / "result" / "progress.jsonl", "{\"step\": \"optimise\", \"done\": 1, \"total\": 2}\n");
    WriteText(dir / "assets" / "index.html", "<!doctype html>page");
    WriteText(dir / "assets" / "app" / "viewer.js", "// js");
    WriteText(dir / "assets" / "app" / "read_ply.js", "// js");
    WriteText(dir / "assets" / "vendor" / "playcanvas.min.mjs", "// renderer");
    auto* server = new Server;
    viewer::ViewerSceneOptions scene_options;
    scene_options.input = dir / "result";
    scene_options.save_path = dir / "saved.ply";
    server->scene = std::make_unique<viewer::ViewerScene>(scene_options);
    viewer::ViewerServerOptions options;
    options.port = 0;
    options.assets = dir / "assets";
    options.token = "0123456789abcdef0123456789abcdef";
    server->server = std::make_unique<viewer::ViewerServer>(*server->scene, options);
    server->thread = std::thread([server] { server->server->Run(); });
    server->thread.detach();
    return server;
  }();
  return *s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Server& s = Running();
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(s.server->port()));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  // The server may still be starting on the first input.
  for (int i = 0; i < 200 && ::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::size_t sent = 0;
  while (sent < size) {
    const ssize_t n = ::send(fd, data + sent, size - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  ::shutdown(fd, SHUT_WR);  // the request ends here: the server must not wait for more
  timeval timeout{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  char buffer[1 << 16];
  while (::recv(fd, buffer, sizeof buffer, 0) > 0) {
  }
  ::close(fd);
  return 0;
}

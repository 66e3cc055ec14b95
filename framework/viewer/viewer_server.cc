#include "framework/viewer/viewer_server.h"

#include <httplib.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <random>
#include <unordered_map>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/report/progress_log.h"

namespace ccgs::viewer {
namespace fs = std::filesystem;
using nlohmann::json;

std::optional<fs::path> ResolveInside(const fs::path& root, const std::string& relative) {
  const fs::path requested(relative);
  if (relative.empty() || requested.is_absolute() || relative.find('\0') != std::string::npos) return std::nullopt;
  for (const auto& part : requested) {
    if (part == "..") return std::nullopt;
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return std::nullopt;
  // canonical() follows links, so a link inside the folder that points outside it is caught here.
  const fs::path file = fs::canonical(base / requested, ec);
  if (ec || !fs::is_regular_file(file, ec)) return std::nullopt;
  const auto mismatch = std::mismatch(base.begin(), base.end(), file.begin(), file.end());
  if (mismatch.first != base.end()) return std::nullopt;
  return file;
}

std::string NewToken() {
  std::random_device device;
  static const char* hex = "0123456789abcdef";
  std::string token;
  for (int i = 0; i < 8; ++i) {
    const std::uint32_t bits = device() & 0xffffu;
    for (int shift = 12; shift >= 0; shift -= 4) token.push_back(hex[(bits >> shift) & 0xf]);
  }
  return token;
}

fs::path ViewerAssetsDir() {
  char buffer[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  CCGS_CHECK(n > 0, "view: cannot find the running executable (/proc/self/exe)");
  buffer[n] = '\0';
  return (fs::path(buffer).parent_path() / CCGS_VIEWER_DIR_FROM_BIN).lexically_normal();
}

namespace {

const std::unordered_map<std::string, std::string>& ContentTypes() {
  static const std::unordered_map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".png", "image/png"}, {".svg", "image/svg+xml"},
      {".glb", "model/gltf-binary"}, {".gltf", "model/gltf+json"}, {".wasm", "application/wasm"}};
  return types;
}

std::string ContentTypeOf(const fs::path& path) {
  const auto it = ContentTypes().find(path.extension().string());
  return it == ContentTypes().end() ? "application/octet-stream" : it->second;
}

void SendError(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(json{{"error", message}}.dump(), "application/json");
}

// Streams a file (downloads can be hundreds of megabytes) without holding it in memory.
void SendFile(httplib::Response& res, const fs::path& file) {
  const auto size = static_cast<std::size_t>(fs::file_size(file));
  auto stream = std::make_shared<std::ifstream>(file, std::ios::binary);
  res.set_header("Cache-Control", "no-store");
  res.set_content_provider(size, ContentTypeOf(file),
                           [stream](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             std::vector<char> buffer(std::min<std::size_t>(length, 1 << 20));
                             stream->seekg(static_cast<std::streamoff>(offset));
                             stream->read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
                             sink.write(buffer.data(), static_cast<std::size_t>(stream->gcount()));
                             return stream->gcount() > 0;
                           });
}

bool IsLoopback(const std::string& host) { return host == "127.0.0.1" || host == "localhost" || host == "::1"; }

}  // namespace

struct ViewerServer::Impl {
  ViewerScene& scene;
  ViewerServerOptions options;
  httplib::Server http;
  int port = 0;

  Impl(ViewerScene& s, ViewerServerOptions o) : scene(s), options(std::move(o)) {}

  // Serves `relative` from `root`, refusing anything outside it.
  void ServeFrom(const fs::path& root, const std::string& relative, httplib::Response& res) {
    const auto file = ResolveInside(root, relative);
    if (!file) {
      const bool escapes = relative.find("..") != std::string::npos || (!relative.empty() && relative[0] == '/');
      SendError(res, escapes ? 403 : 404,
                escapes ? "refused: '" + relative + "' is outside the served folder" : "not found: " + relative);
      return;
    }
    SendFile(res, *file);
  }

  bool HostAllowed(const httplib::Request& req) const {
    if (!IsLoopback(options.host)) return true;  // the user chose to serve beyond this machine
    const std::string host = req.get_header_value("Host");
    const auto colon = host.rfind(':');
    const std::string name = colon == std::string::npos ? host : host.substr(0, colon);
    return host.empty() || IsLoopback(name) || name == "[::1]";
  }

  void Routes() {
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!HostAllowed(req)) {
        SendError(res, 403, "refused: the Host header '" + req.get_header_value("Host") + "' is not this machine");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (req.method != "GET" && req.method != "HEAD" && req.get_header_value("X-Ccgs-Token") != options.token) {
        SendError(res, 403, "refused: changes need the token `ccgs view` printed (header X-Ccgs-Token)");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr error) {
      try {
        std::rethrow_exception(error);
      } catch (const InputError& e) {
        SendError(res, 400, e.what());
      } catch (const std::exception& e) {
        SendError(res, 500, e.what());
      }
    });
    http.Get("/", [this](const httplib::Request&, httplib::Response& res) {
      ServeFrom(options.assets, "index.html", res);
    });
    http.Get(R"(/app/(.*))", [this](const httplib::Request& req, httplib::Response& res) {
      ServeFrom(options.assets / "app", req.matches[1], res);
    });
    http.Get(R"(/vendor/(.*))", [this](const httplib::Request& req, httplib::Response& res) {
      ServeFrom(options.assets / "vendor", req.matches[1], res);
    });
    http.Get(R"(/files/(.*))", [this](const httplib::Request& req, httplib::Response& res) {
      const std::string relative = req.matches[1];
      if (relative.find("..") == std::string::npos && !scene.MayServe(relative)) {
        return SendError(res, 403, "refused: '" + relative + "' is not part of the field `ccgs view` shows");
      }
      ServeFrom(scene.root(), relative, res);
    });
    http.Get("/api/scene", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(scene.Describe().dump(), "application/json");
    });
    // The run's progress log as it stands (it grows while a run is still going).
    http.Get("/api/progress", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(json(report::ReadProgressLog(scene.root() / "progress.jsonl")).dump(), "application/json");
    });
    http.Get(R"(/api/chunk/(\d+)\.(ply|points))", [this](const httplib::Request& req, httplib::Response& res) {
      const std::size_t k = std::stoull(req.matches[1]);
      if (k >= scene.chunk_count()) return SendError(res, 404, "no chunk " + std::to_string(k));
      const auto start = std::chrono::steady_clock::now();
      std::string bytes = req.matches[2] == "ply" ? scene.ChunkPly(k) : scene.ChunkPoints(k);
      // How long the chunk took to encode, for the page's resource timing (bench_viewer reads it).
      const double encode_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      res.set_header("Server-Timing", "encode;dur=" + std::to_string(encode_ms));
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Ccgs-Version", std::to_string(scene.version()));
      res.set_content(bytes, "application/octet-stream");
    });
    http.Post("/api/edit", [this](const httplib::Request& req, httplib::Response& res) {
      json request;
      try {
        request = json::parse(req.body);
      } catch (const json::exception& e) {
        return SendError(res, 400, std::string("edit: the request is not JSON (") + e.what() + ")");
      }
      res.set_content(scene.Edit(request).dump(), "application/json");
    });
    http.Post("/api/save", [this](const httplib::Request&, httplib::Response& res) {
      const fs::path written = scene.Save();
      CCGS_INFO("view: saved the edited field to " << written.string());
      res.set_content(json{{"saved", written.string()}, {"version", scene.version()}}.dump(), "application/json");
    });
  }
};

ViewerServer::ViewerServer(ViewerScene& scene, ViewerServerOptions options)
    : impl_(std::make_unique<Impl>(scene, std::move(options))) {
  auto& o = impl_->options;
  if (o.token.empty()) o.token = NewToken();
  for (const char* needed : {"index.html", "app/viewer.js", "app/read_ply.js", "vendor/playcanvas.min.mjs"}) {
    CCGS_CHECK_INPUT(fs::is_regular_file(o.assets / needed),
                     "view: the viewer's files are missing: " << (o.assets / needed).string()
                         << " (build with the viewer renderer installed: scripts/install_viewer, then reconfigure)");
  }
  CCGS_CHECK_INPUT(o.port >= 0 && o.port <= 65535, "view: --port " << o.port << " is not a port number (0..65535)");
  impl_->Routes();
  // httplib's default also sets SO_REUSEPORT, which lets a second server share a taken port
  // (each would get some of the requests); keep only SO_REUSEADDR, so a restart binds at once.
  impl_->http.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  if (o.port == 0) {
    impl_->port = impl_->http.bind_to_any_port(o.host);
    CCGS_CHECK_INPUT(impl_->port > 0, "view: cannot listen on " << o.host << " (no free port, or not an address of this machine)");
  } else {
    CCGS_CHECK_INPUT(impl_->http.bind_to_port(o.host, o.port),
                     "view: port " << o.port << " on " << o.host
                                   << " is already in use (or not an address of this machine); pass --port N for "
                                      "another port, or --port 0 for any free one");
    impl_->port = o.port;
  }
}

ViewerServer::~ViewerServer() { Stop(); }

int ViewerServer::port() const { return impl_->port; }
const std::string& ViewerServer::token() const { return impl_->options.token; }

std::string ViewerServer::url() const {
  const std::string& host = impl_->options.host;
  const std::string shown = host == "0.0.0.0" ? "127.0.0.1" : host;
  return "http://" + shown + ":" + std::to_string(impl_->port) + "/?token=" + impl_->options.token;
}

void ViewerServer::Run() { impl_->http.listen_after_bind(); }

void ViewerServer::Stop() {
  if (impl_ && impl_->http.is_running()) impl_->http.stop();
}

}  // namespace ccgs::viewer

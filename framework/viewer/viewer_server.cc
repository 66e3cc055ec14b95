#include "framework/viewer/viewer_server.h"

#include <httplib.h>
#include <fcntl.h>
#include <sys/stat.h>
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

// An open file descriptor, closed with its last owner.
struct FileHandle {
  int fd = -1;
  explicit FileHandle(int f) : fd(f) {}
  ~FileHandle() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens `file` for serving: never through a link (O_NOFOLLOW, so a link swapped in after the
// check is refused), never a FIFO or device (O_NONBLOCK, then fstat), never a file with a second
// hard link (its other name may lie outside the served folder). "" and the handle on success,
// else why not.
std::string OpenServable(const fs::path& file, std::shared_ptr<FileHandle>* handle, std::uint64_t* size) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return "cannot be opened";
  auto h = std::make_shared<FileHandle>(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return "is not a regular file";
  if (st.st_nlink != 1) return "has another hard link";
  *size = static_cast<std::uint64_t>(st.st_size);
  *handle = std::move(h);
  return "";
}

// Streams a file (downloads can be hundreds of megabytes) without holding it in memory.
void SendFile(httplib::Response& res, const fs::path& file, const std::string& name) {
  std::shared_ptr<FileHandle> handle;
  std::uint64_t size = 0;
  if (const std::string problem = OpenServable(file, &handle, &size); !problem.empty()) {
    res.status = 403;
    res.set_content(json{{"error", "refused: '" + name + "' " + problem}}.dump(), "application/json");
    return;
  }
  res.set_header("Cache-Control", "no-store");
  res.set_content_provider(static_cast<std::size_t>(size), ContentTypeOf(file),
                           [handle](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             std::vector<char> buffer(std::min<std::size_t>(length, 1 << 20));
                             const ssize_t n = ::pread(handle->fd, buffer.data(), buffer.size(),
                                                       static_cast<off_t>(offset));
                             if (n <= 0) return false;
                             sink.write(buffer.data(), static_cast<std::size_t>(n));
                             return true;
                           });
}

// JSON parsed with its nesting bounded while it is read (a deeply nested body would otherwise
// grow a tree whose recursive handling overflows the stack).
constexpr int kMaxJsonDepth = 16;
json ParseBoundedJson(const std::string& body) {
  return json::parse(body, [](int depth, json::parse_event_t, json&) {
    if (depth > kMaxJsonDepth) {
      throw InputError("edit: the request is nested more than " + std::to_string(kMaxJsonDepth) + " deep");
    }
    return true;
  });
}

// The largest body each endpoint reads (checked from Content-Length before the body is read;
// payload_max_length bounds a body sent without one).
constexpr std::size_t kMaxEditBody = 1 << 20;
constexpr std::size_t kMaxSaveBody = 4096;
constexpr std::uint64_t kMaxProgressLog = std::uint64_t{256} << 20;

bool HasDotDotComponent(const std::string& relative) {
  for (const auto& part : fs::path(relative)) {
    if (part == "..") return true;
  }
  return false;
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
      const bool escapes = HasDotDotComponent(relative) || (!relative.empty() && relative[0] == '/');
      SendError(res, escapes ? 403 : 404,
                escapes ? "refused: '" + relative + "' is outside the served folder" : "not found: " + relative);
      return;
    }
    SendFile(res, *file, relative);
  }

  // Same origin: the page this server served has Origin http://<the Host header it was fetched from>.
  static bool OriginAllowed(const httplib::Request& req, const std::string& origin) {
    const std::string host = req.get_header_value("Host");
    return !host.empty() && origin == "http://" + host;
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
      const bool changes = req.method != "GET" && req.method != "HEAD";
      if (changes && req.get_header_value("X-Ccgs-Token") != options.token) {
        SendError(res, 403, "refused: changes need the token `ccgs view` printed (header X-Ccgs-Token)");
        return httplib::Server::HandlerResponse::Handled;
      }
      // A page of another site may not make changes even with the token (it could only have it
      // by a leak, but the check costs nothing).
      const std::string origin = req.get_header_value("Origin");
      if (changes && !origin.empty() && !OriginAllowed(req, origin)) {
        SendError(res, 403, "refused: changes from the page of another origin (" + origin + ")");
        return httplib::Server::HandlerResponse::Handled;
      }
      // Bodies: /api/edit's is small, /api/save's is an empty JSON object (ignored), other paths
      // have none. Refused before it is read.
      const std::size_t declared =
          req.has_header("Content-Length") ? std::strtoull(req.get_header_value("Content-Length").c_str(), nullptr, 10) : 0;
      const std::size_t allowed = req.path == "/api/edit" ? kMaxEditBody : req.path == "/api/save" ? kMaxSaveBody : 0;
      if (declared > allowed) {
        SendError(res, 413, "refused: a body of " + std::to_string(declared) + " bytes for " + req.path +
                                " (at most " + std::to_string(allowed) + ")");
        res.set_header("Connection", "close");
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
      // The allow-list applies to every name ("backup..2024.txt" included); ".." components are
      // refused by ResolveInside whatever the list says.
      if (HasDotDotComponent(relative)) {
        return SendError(res, 403, "refused: '" + relative + "' is outside the served folder");
      }
      if (!scene.MayServe(relative)) {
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
      // Only a regular file of a bounded size: a FIFO or /dev/zero planted as progress.jsonl would
      // hang or fill the server.
      const fs::path log = scene.root() / "progress.jsonl";
      std::shared_ptr<FileHandle> handle;
      std::uint64_t size = 0;
      std::error_code ec;
      if (!fs::exists(fs::symlink_status(log, ec))) {
        res.set_content("[]", "application/json");
        return;
      }
      if (const std::string problem = OpenServable(log, &handle, &size); !problem.empty() || size > kMaxProgressLog) {
        return SendError(res, 403, "refused: progress.jsonl " + (problem.empty() ? "is larger than any run writes" : problem));
      }
      res.set_content(json(report::ReadProgressLog(log)).dump(), "application/json");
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
        request = ParseBoundedJson(req.body);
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
  // Slow or stalled clients: a read that waits longer than this ends the connection, a body sent
  // without Content-Length is bounded, and enough workers serve that a few slow clients cannot
  // hold them all.
  impl_->http.set_read_timeout(5, 0);
  impl_->http.set_write_timeout(10, 0);
  impl_->http.set_keep_alive_timeout(5);
  impl_->http.set_keep_alive_max_count(1000);
  impl_->http.set_payload_max_length(kMaxEditBody);
  impl_->http.new_task_queue = [] { return new httplib::ThreadPool(64); };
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

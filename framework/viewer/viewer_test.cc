// The viewer server over real HTTP on a free port: what it serves, what it refuses (paths outside
// the folder, changes without the token, foreign Host headers) and a taken port. The page itself
// is tested in a browser (tests/browser).
#include <gtest/gtest.h>
#include <httplib.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <thread>
#include <vector>

#include "framework/core/check.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"
#include "framework/viewer/viewer_server.h"

namespace ccgs::viewer {
namespace {
namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

class ViewerServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ccgs_viewer_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    scene::RandomFieldOptions o;
    o.gaussians = 150;
    o.objects = 3;
    o.unlabelled_every = 10;
    field_ = scene::RandomField(o);
    fs::create_directories(dir_ / "result");
    scene::WriteFieldPly(dir_ / "result" / "field.ply", field_);
    WriteText(dir_ / "secret.txt", "outside the result folder");
    WriteText(dir_ / "assets" / "index.html", "<!doctype html>page");
    WriteText(dir_ / "assets" / "app" / "viewer.js", "// js");
    WriteText(dir_ / "assets" / "app" / "read_ply.js", "// js");
    WriteText(dir_ / "assets" / "vendor" / "playcanvas.min.mjs", "// renderer");
    ViewerSceneOptions scene_options;
    scene_options.input = dir_ / "result";
    scene_options.chunk_size = 64;
    scene_options.first_chunk_size = 32;  // chunks of 32, 64, 54
    scene_ = std::make_unique<ViewerScene>(scene_options);
    ViewerServerOptions server_options;
    server_options.port = 0;
    server_options.assets = dir_ / "assets";
    server_ = std::make_unique<ViewerServer>(*scene_, server_options);
    thread_ = std::thread([this] { server_->Run(); });
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
    for (int i = 0; i < 200 && !client_->Get("/api/scene"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  void TearDown() override {
    server_->Stop();
    thread_.join();
    fs::remove_all(dir_);
  }
  httplib::Headers WithToken() const { return {{"X-Ccgs-Token", server_->token()}}; }

  fs::path dir_;
  sdk::GaussianField field_;
  std::unique_ptr<ViewerScene> scene_;
  std::unique_ptr<ViewerServer> server_;
  std::thread thread_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(ViewerServerTest, DescribesTheFieldAndServesEveryGaussianOnceInChunks) {
  const auto res = client_->Get("/api/scene");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const auto info = nlohmann::json::parse(res->body);
  EXPECT_EQ(info["gaussians"], 150);
  EXPECT_EQ(info["sh_degree"], 3);
  EXPECT_EQ(info["chunks"], 3);
  ASSERT_EQ(info["objects"].size(), 3u);
  EXPECT_EQ(info["objects"][0]["id"], 1);
  EXPECT_EQ(info["field"], "field.ply");
  EXPECT_EQ(info["background"], nlohmann::json::parse("[0.0, 0.0, 0.0]"));  // black unless asked

  // The chunks' points, together, are the field's Gaussians, each once.
  std::vector<int> seen(field_.size(), 0);
  std::size_t total = 0;
  for (int k = 0; k < 3; ++k) {
    const auto points = client_->Get("/api/chunk/" + std::to_string(k) + ".points");
    ASSERT_TRUE(points);
    ASSERT_EQ(points->status, 200);
    ASSERT_EQ(points->body.size() % 20, 0u);
    const std::size_t n = points->body.size() / 20;
    EXPECT_EQ(n, k == 0 ? 32u : k == 1 ? 64u : 54u);
    for (std::size_t j = 0; j < n; ++j) {
      float xyz[3];
      std::int32_t label;
      std::memcpy(xyz, points->body.data() + j * 20, 12);
      std::memcpy(&label, points->body.data() + j * 20 + 16, 4);
      for (std::size_t i = 0; i < field_.size(); ++i) {
        if (field_.means[i * 3] == xyz[0] && field_.means[i * 3 + 1] == xyz[1] && field_.means[i * 3 + 2] == xyz[2]) {
          ++seen[i];
          EXPECT_EQ(label, field_.labels[i]);
        }
      }
    }
    total += n;
    // The PLY of the same chunk holds the same number of Gaussians, with the full SH.
    const auto ply = client_->Get("/api/chunk/" + std::to_string(k) + ".ply");
    ASSERT_TRUE(ply);
    const fs::path file = dir_ / ("chunk" + std::to_string(k) + ".ply");
    std::ofstream(file, std::ios::binary) << ply->body;
    const sdk::GaussianField chunk = scene::ReadFieldPly(file);
    EXPECT_EQ(chunk.size(), n);
    EXPECT_EQ(chunk.sh_degree, 3);
  }
  EXPECT_EQ(total, field_.size());
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(field_.size()));
  EXPECT_EQ(client_->Get("/api/chunk/3.ply")->status, 404);
}

TEST_F(ViewerServerTest, ServesFilesOfTheResultFolderAndNothingOutsideIt) {
  const auto ok = client_->Get("/files/field.ply");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  EXPECT_EQ(ok->body.size(), fs::file_size(dir_ / "result" / "field.ply"));
  for (const char* path : {"/files/../secret.txt", "/files/%2e%2e/secret.txt", "/files/..%2fsecret.txt",
                           "/app/../../secret.txt", "/vendor/%2e%2e/%2e%2e/secret.txt", "/files//etc/passwd"}) {
    const auto res = client_->Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 403) << path;
    EXPECT_EQ(res->body.find("outside the result folder"), std::string::npos) << path;
    EXPECT_NE(res->body.find("refused"), std::string::npos) << path << ": " << res->body;
  }
  // A link inside the folder that leads out is not followed.
  fs::create_symlink(dir_ / "secret.txt", dir_ / "result" / "link.txt");
  const auto link = client_->Get("/files/link.txt");
  ASSERT_TRUE(link);
  EXPECT_NE(link->status, 200);
  EXPECT_EQ(link->body.find("outside the result folder"), std::string::npos);
  EXPECT_EQ(client_->Get("/files/missing.ply")->status, 404);
  EXPECT_EQ(client_->Get("/")->body, "<!doctype html>page");
}

TEST_F(ViewerServerTest, AFieldGivenAloneServesOnlyItselfAndItsExports) {
  WriteText(dir_ / "result" / "notes.txt", "private notes beside the field");
  ViewerSceneOptions options;
  options.input = dir_ / "result" / "field.ply";
  const ViewerScene alone(options);
  EXPECT_TRUE(alone.MayServe("field.ply"));
  EXPECT_FALSE(alone.MayServe("notes.txt"));
  EXPECT_FALSE(alone.MayServe("summary.json"));
  EXPECT_TRUE(scene_->MayServe("notes.txt"));  // a result folder is served whole
  // The page draws the field over the background it is given (the one it was trained over).
  options.background = {1.f, 0.5f, 0.25f};
  EXPECT_EQ(ViewerScene(options).Describe()["background"], nlohmann::json::parse("[1.0, 0.5, 0.25]"));
}

TEST(ResolveInside, RefusesEveryWayOut) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_viewer_resolve_" + std::to_string(::getpid()));
  fs::create_directories(dir / "a");
  std::ofstream(dir / "a" / "f.txt") << "x";
  EXPECT_EQ(ResolveInside(dir, "a/f.txt"), fs::canonical(dir / "a" / "f.txt"));
  EXPECT_FALSE(ResolveInside(dir, "a/../a/f.txt"));
  EXPECT_FALSE(ResolveInside(dir / "a", "../a/f.txt"));
  EXPECT_FALSE(ResolveInside(dir, (dir / "a" / "f.txt").string()));
  EXPECT_FALSE(ResolveInside(dir, "a"));  // a folder is not a file
  EXPECT_FALSE(ResolveInside(dir, ""));
  fs::remove_all(dir);
}

TEST_F(ViewerServerTest, ChangesNeedTheToken) {
  const std::string body = R"({"remove": [1]})";
  const auto refused = client_->Post("/api/edit", body, "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 403);
  EXPECT_NE(refused->body.find("token"), std::string::npos);
  const auto wrong = client_->Post("/api/edit", {{"X-Ccgs-Token", "0123"}}, body, "application/json");
  EXPECT_EQ(wrong->status, 403);
  EXPECT_EQ(scene_->Describe()["gaussians"], 150);
  EXPECT_EQ(client_->Post("/api/save", "", "application/json")->status, 403);
  EXPECT_FALSE(fs::exists(scene_->save_path()));

  const std::size_t object1 = std::count(field_.labels.begin(), field_.labels.end(), 1);
  const auto done = client_->Post("/api/edit", WithToken(), body, "application/json");
  ASSERT_TRUE(done);
  ASSERT_EQ(done->status, 200) << done->body;
  EXPECT_EQ(nlohmann::json::parse(done->body)["gaussians"], 150 - object1);
  EXPECT_EQ(scene_->version(), 1);

  const auto bad = client_->Post("/api/edit", WithToken(), R"({"remove": [99]})", "application/json");
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("99"), std::string::npos) << bad->body;

  const auto saved = client_->Post("/api/save", WithToken(), "", "application/json");
  ASSERT_EQ(saved->status, 200) << saved->body;
  EXPECT_EQ(scene_->save_path(), dir_ / "result" / "field_edited.ply");
  const sdk::GaussianField edited = scene::ReadFieldPly(scene_->save_path());
  EXPECT_EQ(edited.size(), 150 - object1);
  EXPECT_EQ(std::count(edited.labels.begin(), edited.labels.end(), 1), 0);
  // The input is untouched.
  EXPECT_EQ(scene::ReadFieldPly(dir_ / "result" / "field.ply").size(), 150u);
}

// One raw request (headers only), answered before any body is sent: the status line.
std::string RawStatusLine(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd);
    return "no connection";
  }
  ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  std::string answer;
  char buffer[4096];
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  while (answer.find("\r\n") == std::string::npos) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    answer.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return answer.substr(0, answer.find("\r\n"));
}

TEST_F(ViewerServerTest, SurvivesHostileRequests) {
  // A deeply nested body (with the token) is refused, not followed down.
  const std::string nested = std::string(100000, '[') + std::string(100000, ']');
  const auto deep = client_->Post("/api/edit", WithToken(), nested, "application/json");
  ASSERT_TRUE(deep);
  EXPECT_EQ(deep->status, 400);
  EXPECT_NE(deep->body.find("nested more than 16 deep"), std::string::npos) << deep->body;
  // A huge body is refused from its Content-Length, before it is read: the token first, then the size.
  const std::string big = "POST /api/edit HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 600000000\r\n";
  EXPECT_EQ(RawStatusLine(server_->port(), big + "\r\n"), "HTTP/1.1 403 Forbidden");
  EXPECT_EQ(RawStatusLine(server_->port(), big + "X-Ccgs-Token: " + server_->token() + "\r\n\r\n"),
            "HTTP/1.1 413 Payload Too Large");
  // Another site's page, even with the token.
  httplib::Headers foreign = WithToken();
  foreign.emplace("Origin", "http://evil.example");
  EXPECT_EQ(client_->Post("/api/edit", foreign, R"({"remove": [1]})", "application/json")->status, 403);
  // 64-bit ids are checked, not wrapped to 32 bits (4294967298 is not object 2), and offsets are finite as floats.
  const auto wrapped = client_->Post("/api/edit", WithToken(), R"({"remove": [4294967298]})", "application/json");
  EXPECT_EQ(wrapped->status, 400);
  EXPECT_NE(wrapped->body.find("4294967298 is not an object id"), std::string::npos) << wrapped->body;
  const auto far = client_->Post("/api/edit", WithToken(), R"({"move": [{"id": 1, "offset": [1e39, 0, 0]}]})",
                                 "application/json");
  EXPECT_EQ(far->status, 400);
  EXPECT_EQ(scene_->version(), 0);
  // A hard link to a file outside the folder is not served; nor is a FIFO as the progress log.
  fs::create_hard_link(dir_ / "secret.txt", dir_ / "result" / "hard.txt");
  const auto hard = client_->Get("/files/hard.txt");
  EXPECT_EQ(hard->status, 403);
  EXPECT_EQ(hard->body.find("outside the result folder"), std::string::npos);
  ASSERT_EQ(::mkfifo((dir_ / "result" / "progress.jsonl").c_str(), 0644), 0);
  const auto fifo = client_->Get("/api/progress");
  ASSERT_TRUE(fifo);
  EXPECT_EQ(fifo->status, 403);
  EXPECT_EQ(client_->Get("/files/progress.jsonl")->status, 404);  // not a regular file: not there to serve
}

TEST_F(ViewerServerTest, TheAllowListAppliesToEveryName) {
  WriteText(dir_ / "result" / "backup..2024.txt", "not part of the field");
  ViewerSceneOptions options;
  options.input = dir_ / "result" / "field.ply";
  ViewerScene alone(options);
  ViewerServerOptions server_options;
  server_options.port = 0;
  server_options.assets = dir_ / "assets";
  ViewerServer server(alone, server_options);
  std::thread thread([&] { server.Run(); });
  httplib::Client client("127.0.0.1", server.port());
  for (int i = 0; i < 200 && !client.Get("/api/scene"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto res = client.Get("/files/backup..2024.txt");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 403);
  EXPECT_NE(res->body, "not part of the field");
  EXPECT_NE(res->body.find("refused"), std::string::npos) << res->body;
  EXPECT_EQ(client.Get("/files/field.ply")->status, 200);
  server.Stop();
  thread.join();
}

TEST_F(ViewerServerTest, AMoveShiftsEveryGaussianOfTheObjectAndNoOther) {
  const auto moved = client_->Post("/api/edit", WithToken(), R"({"move": [{"id": 2, "offset": [0.5, -1, 2]}]})",
                                   "application/json");
  ASSERT_EQ(moved->status, 200) << moved->body;
  EXPECT_EQ(nlohmann::json::parse(moved->body)["edits"][0]["edit"], "move");
  std::size_t shifted = 0, same = 0;
  for (std::size_t k = 0; k < scene_->chunk_count(); ++k) {
    const std::string points = scene_->ChunkPoints(k);
    for (std::size_t j = 0; j < points.size() / 20; ++j) {
      float xyz[3];
      std::int32_t label;
      std::memcpy(xyz, points.data() + j * 20, 12);
      std::memcpy(&label, points.data() + j * 20 + 16, 4);
      // Find the Gaussian it was: the same label, centre at xyz - offset (moved) or xyz (not moved).
      const float dx = label == 2 ? 0.5f : 0, dy = label == 2 ? -1.f : 0, dz = label == 2 ? 2.f : 0;
      for (std::size_t i = 0; i < field_.size(); ++i) {
        if (field_.labels[i] == label && std::abs(field_.means[i * 3] + dx - xyz[0]) < 1e-5f &&
            std::abs(field_.means[i * 3 + 1] + dy - xyz[1]) < 1e-5f && std::abs(field_.means[i * 3 + 2] + dz - xyz[2]) < 1e-5f) {
          ++(label == 2 ? shifted : same);
          break;
        }
      }
    }
  }
  const std::size_t object2 = std::count(field_.labels.begin(), field_.labels.end(), 2);
  EXPECT_EQ(shifted, object2);
  EXPECT_EQ(same, field_.size() - object2);
  const auto malformed = client_->Post("/api/edit", WithToken(), R"({"move": [{"id": 2, "offset": [1, 2]}]})", "application/json");
  EXPECT_EQ(malformed->status, 400);
  EXPECT_NE(malformed->body.find("offset"), std::string::npos);
}

TEST_F(ViewerServerTest, ServesTheProgressLogAsItStands) {
  EXPECT_EQ(client_->Get("/api/progress")->body, "[]");
  std::ofstream(dir_ / "result" / "progress.jsonl")
      << "{\"step\":\"optimise\",\"done\":10,\"total\":20,\"figures\":{\"loss\":0.5}}\n"
      << "{\"step\":\"optimise\",\"done\":20,\"total\":20,\"figures\":{\"loss\":0.25}}\n";
  const auto events = nlohmann::json::parse(client_->Get("/api/progress")->body);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1]["figures"]["loss"], 0.25);
}

// Clients that connect and then stall, more of them than the server has workers: each is cut
// off by the read timeout, and a normal request made meanwhile is still answered.
TEST_F(ViewerServerTest, StalledClientsDoNotStarveTheOthers) {
  constexpr int kStalled = 100;  // the pool has 64 workers
  std::vector<int> stalled;
  for (int i = 0; i < kStalled; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(server_->port()));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    const std::string partial = "GET /api/scene HTTP/1.1\r\nHost: 127.0.0.1\r\n";  // never finished
    ::send(fd, partial.data(), partial.size(), MSG_NOSIGNAL);
    stalled.push_back(fd);
  }
  const auto start = std::chrono::steady_clock::now();
  httplib::Client other("127.0.0.1", server_->port());
  other.set_connection_timeout(20, 0);
  other.set_read_timeout(20, 0);
  const auto answer = other.Get("/api/scene");
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(answer) << "no answer while " << kStalled << " clients stall";
  EXPECT_EQ(answer->status, 200);
  EXPECT_LT(waited, 15.0) << "the request waited for every stalled client in turn";
  std::printf("answered after %.1f s with %d clients stalled\n", waited, kStalled);
  // Every stalled connection is ended by the server (whatever it says first, recv then sees the
  // end of the stream); none is kept open.
  int closed = 0;
  for (const int fd : stalled) {
    timeval timeout{12, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    char buffer[512];
    ssize_t n = 0;
    while ((n = ::recv(fd, buffer, sizeof buffer, 0)) > 0) {
    }
    closed += n == 0;
    ::close(fd);
  }
  EXPECT_EQ(closed, kStalled);
}

TEST_F(ViewerServerTest, AnswersOnlyRequestsAddressedToThisMachine) {
  const auto foreign = client_->Get("/api/scene", {{"Host", "attacker.example:8765"}});
  ASSERT_TRUE(foreign);
  EXPECT_EQ(foreign->status, 403);
  EXPECT_EQ(client_->Get("/api/scene", {{"Host", "localhost"}})->status, 200);
}

TEST_F(ViewerServerTest, ATakenPortIsAClearError) {
  ViewerServerOptions options;
  options.port = server_->port();
  options.assets = dir_ / "assets";
  try {
    ViewerServer second(*scene_, options);
    FAIL() << "a second server bound the same port";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "view: port " + std::to_string(server_->port()) +
                                         " on 127.0.0.1 is already in use (or not an address of this machine); pass "
                                         "--port N for another port, or --port 0 for any free one");
  }
}

TEST_F(ViewerServerTest, MissingAssetsAreNamed) {
  ViewerServerOptions options;
  options.port = 0;
  options.assets = dir_ / "nowhere";
  try {
    ViewerServer server(*scene_, options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir_ / "nowhere" / "index.html").string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ccgs::viewer

// The viewer's HTTP API (viewer/viewer_server.h): endpoints, bind address, client limit, and that
// slow or stuck clients never hold up the pipeline side.
#include "viewer/viewer_server.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/error.h"
#include "support/test_paths.h"
#include "viewer/web_assets.h"

namespace dkvins::viewer {
namespace {

ViewerOptions AnyPort() {
  ViewerOptions o;
  o.port = 0;
  return o;
}

pipeline::ObservedFrame Frame(int i, int features = 50) {
  pipeline::ObservedFrame f;
  f.t = static_cast<Timestamp>(i) * 50'000'000;
  f.index = i;
  f.T_W_B = SE3(Quat::Identity(), Vec3(0.01 * i, 0, 0));
  for (int k = 0; k < features; ++k) f.features.push_back({static_cast<FeatureId>(k), 1.f * k, 2.f * k, k % 30 + 1, k % 2 == 0});
  return f;
}

// Reads the event stream until `stop` says so or `limit` passes; returns what was read.
std::string ReadEvents(int port, const std::function<bool(const std::string&)>& stop,
                       std::chrono::seconds limit = std::chrono::seconds(10)) {
  httplib::Client cli("127.0.0.1", port);
  cli.set_read_timeout(limit.count(), 0);
  std::string got;
  const auto t0 = std::chrono::steady_clock::now();
  cli.Get("/api/events", [&](const char* data, size_t n) {
    got.append(data, n);
    return !stop(got) && std::chrono::steady_clock::now() - t0 < limit;
  });
  return got;
}

// Connects and sends the request for the event stream, then never reads.
int StuckClient(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  int small = 4096;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) return -1;
  const std::string req = "GET /api/events HTTP/1.1\r\nHost: x\r\n\r\n";
  if (write(fd, req.data(), req.size()) != static_cast<ssize_t>(req.size())) return -1;
  return fd;
}

TEST(ViewerServer, ServesThePageAndItsModules) {
  auto live = std::make_shared<LiveState>();
  ViewerServer server(AnyPort(), live);
  server.Start();
  httplib::Client cli("127.0.0.1", server.port());
  auto page = cli.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("dkvins viewer"), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
  auto js = cli.Get("/viewer.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  auto three = cli.Get("/vendor/three.module.js");
  ASSERT_TRUE(three);
  if (MissingWebAssets().empty()) {
    EXPECT_EQ(three->status, 200);
    EXPECT_GT(three->body.size(), 100000u);
  } else {
    EXPECT_EQ(three->status, 404);  // not bundled: the page says so in one line (see /api/status)
  }
  auto missing = cli.Get("/nosuch.js");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
}

TEST(ViewerServer, StatusSaysLiveAndWhatIsMissing) {
  auto live = std::make_shared<LiveState>();
  ViewerServer server(AnyPort(), live);
  server.Start();
  httplib::Client cli("127.0.0.1", server.port());
  auto res = cli.Get("/api/status");
  ASSERT_TRUE(res);
  const auto j = nlohmann::json::parse(res->body);
  EXPECT_EQ(j["mode"], "live");
  EXPECT_EQ(j["clients"], 0);
  EXPECT_EQ(j["missing_assets"], std::string(MissingWebAssets()));
}

TEST(ViewerServer, BindsToLoopbackOnlyByDefault) {
  EXPECT_EQ(ViewerOptions().bind, "127.0.0.1");
  auto live = std::make_shared<LiveState>();
  ViewerServer server(AnyPort(), live);
  server.Start();
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  // Another address of this machine must not be taken: binding it on the same port works only
  // when the server holds 127.0.0.1 alone (a server on 0.0.0.0 would make this bind fail).
  ifaddrs* ifs = nullptr;
  ASSERT_EQ(getifaddrs(&ifs), 0);
  in_addr other{};
  bool found = false;
  for (ifaddrs* i = ifs; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    const in_addr a = reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr;
    if ((ntohl(a.s_addr) >> 24) != 127) other = a, found = true;
  }
  freeifaddrs(ifs);
  if (!found) GTEST_SKIP() << "no non-loopback IPv4 address on this machine to test against";
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(server.port()));
  a.sin_addr = other;
  EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0) << "the server holds more than 127.0.0.1";
  close(fd);
  // And the same probe does fail against a server bound to every address.
  ViewerOptions all = AnyPort();
  all.bind = "0.0.0.0";
  ViewerServer wide(all, live);
  wide.Start();
  const int fd2 = socket(AF_INET, SOCK_STREAM, 0);
  a.sin_port = htons(static_cast<uint16_t>(wide.port()));
  EXPECT_NE(bind(fd2, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  close(fd2);
}

TEST(ViewerServer, BusyPortIsAConfigErrorNamingTheAddress) {
  auto live = std::make_shared<LiveState>();
  ViewerServer first(AnyPort(), live);
  first.Start();
  ViewerOptions o;
  o.port = first.port();
  ViewerServer second(o, live);
  try {
    second.Start();
    FAIL() << "second server on the same port started";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(o.port)), std::string::npos) << e.what();
  }
}

TEST(ViewerServer, EventStreamCarriesFramesTrajectoryAndTheEnd) {
  auto live = std::make_shared<LiveState>();
  ViewerServer server(AnyPort(), live);
  server.Start();
  for (int i = 1; i <= 5; ++i) live->OnFrame(Frame(i));
  live->OnFinished({});
  const std::string got =
      ReadEvents(server.port(), [](const std::string& s) { return s.find("event: finished") != std::string::npos; });
  EXPECT_NE(got.find("event: hello"), std::string::npos);
  EXPECT_NE(got.find("event: trajectory\ndata: {\"from\":0,"), std::string::npos) << got.substr(0, 400);
  EXPECT_NE(got.find("event: frame"), std::string::npos);
  EXPECT_NE(got.find("\"trajectory_length\":5"), std::string::npos);
}

TEST(ViewerServer, ImageIsTheNewestFrameDownscaledToJpeg) {
  auto live = std::make_shared<LiveState>();
  ViewerOptions o = AnyPort();
  o.image_max_width = 376;
  ViewerServer server(o, live);
  server.Start();
  httplib::Client cli("127.0.0.1", server.port());
  auto none = cli.Get("/api/image.jpg");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 404);
  pipeline::ObservedFrame f = Frame(1);
  f.left = cv::Mat(480, 752, CV_8UC1, cv::Scalar(100));
  live->OnFrame(f);
  auto res = cli.Get("/api/image.jpg");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("X-Frame-Version"), "1");
  const cv::Mat img = cv::imdecode(std::vector<uchar>(res->body.begin(), res->body.end()), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(img.cols, 376);
  EXPECT_EQ(img.rows, 240);
}

TEST(ViewerServer, ClientsBeyondTheLimitGet503) {
  auto live = std::make_shared<LiveState>();
  ViewerOptions o = AnyPort();
  o.max_clients = 1;
  ViewerServer server(o, live);
  server.Start();
  const int fd = StuckClient(server.port());
  ASSERT_GE(fd, 0);
  for (int i = 0; i < 100 && server.clients() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(server.clients(), 1);
  httplib::Client cli("127.0.0.1", server.port());
  auto res = cli.Get("/api/events");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 503);
  close(fd);
}

// A client that never reads fills its socket; its server thread blocks in send. The pipeline's
// calls must still return at once, and another client must still get the newest frame.
TEST(ViewerServer, StuckClientBlocksNeitherThePipelineNorOtherClients) {
  auto live = std::make_shared<LiveState>();
  ViewerServer server(AnyPort(), live);
  server.Start();
  const int fd = StuckClient(server.port());
  ASSERT_GE(fd, 0);
  double worst_ms = 0;
  for (int i = 1; i <= 2000; ++i) {  // ~2000 x 5 KB of events: far more than the socket buffers hold
    const auto t0 = std::chrono::steady_clock::now();
    live->OnFrame(Frame(i, 200));
    worst_ms = std::max(worst_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  // Generous (ASan, loaded CI): a copy of 200 features; a blocked mailbox would take seconds.
  EXPECT_LT(worst_ms, 250.0);
  const std::string got = ReadEvents(server.port(), [](const std::string& s) {
    return s.find("\"index\":2000") != std::string::npos;
  });
  EXPECT_NE(got.find("\"index\":2000"), std::string::npos) << "the second client did not get the newest frame";
  close(fd);
}

TEST(ViewerServer, OfflineRunServesTheRunWithGroundTruthErrors) {
  const auto dir = test::ScratchDir();
  std::filesystem::create_directories(dir);
  {
    std::ofstream est(dir / "trajectory.tum"), gt(dir / "gt.tum");
    for (int i = 0; i < 20; ++i) {
      est << 1.0 + 0.05 * i << " " << 0.1 * i << " 0 0 0 0 0 1\n";
      gt << 1.0 + 0.05 * i << " " << 0.1 * i << " " << (i % 2 ? 0.01 : -0.01) << " 0 0 0 0 1\n";
    }
  }
  auto run = OfflineRun::Load({dir.string(), "", (dir / "gt.tum").string()});
  ViewerServer server(AnyPort(), run);
  server.Start();
  httplib::Client cli("127.0.0.1", server.port());
  auto res = cli.Get("/api/run");
  ASSERT_TRUE(res);
  const auto j = nlohmann::json::parse(res->body);
  EXPECT_EQ(j["mode"], "offline");
  EXPECT_EQ(j["trajectory"].size(), 20u);
  EXPECT_EQ(j["ground_truth"].size(), 20u);
  ASSERT_EQ(j["errors"].size(), 20u);
  EXPECT_NEAR(j["ate_rmse"].get<double>(), 0.01, 5e-4);  // the alignment absorbs a little of the zig-zag
  EXPECT_FALSE(j["map_ply"].get<bool>());
  auto status = cli.Get("/api/status");
  ASSERT_TRUE(status);
  EXPECT_EQ(nlohmann::json::parse(status->body)["mode"], "offline");
  auto image = cli.Get("/api/image.jpg?t=1.0");
  ASSERT_TRUE(image);
  EXPECT_EQ(image->status, 404);  // no dataset given
}

TEST(ViewerServer, OfflineRunRefusesAFolderWithoutATrajectory) {
  const auto dir = test::ScratchDir();
  std::filesystem::create_directories(dir);
  try {
    OfflineRun::Load({dir.string(), "", ""});
    FAIL() << "loaded a folder without trajectory.tum";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no trajectory.tum"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dkvins::viewer

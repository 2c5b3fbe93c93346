#include "viewer/viewer_server.h"

#include <httplib.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/log.h"
#include "viewer/event_messages.h"
#include "viewer/web_assets.h"

namespace dkvins::viewer {
namespace {
void SetText(httplib::Response& res, int status, const std::string& text) {
  res.status = status;
  res.set_content(text + "\n", "text/plain; charset=utf-8");
}

// One event-stream client: its cursor into the live state and when it was last written to.
struct StreamSession {
  ClientCursor cursor;
  bool hello_sent = false;
  std::chrono::steady_clock::time_point last_write = std::chrono::steady_clock::now();
};
}  // namespace

std::string ViewerOptions::Check() const {
  if (port < 0 || port > 65535) return "--viewer-port: must be 0..65535, got " + std::to_string(port);
  if (bind.empty()) return "--viewer-bind: empty address";
  if (max_clients < 1) return "viewer max_clients: must be >= 1";
  if (image_max_width < 16) return "viewer image_max_width: must be >= 16";
  return "";
}

ViewerServer::ViewerServer(const ViewerOptions& options, std::shared_ptr<const LiveState> live)
    : options_(options), live_(std::move(live)), jpeg_(options.image_max_width, 80, options.image_max_hz) {}

ViewerServer::ViewerServer(const ViewerOptions& options, std::shared_ptr<const OfflineRun> run)
    : options_(options), run_(std::move(run)), jpeg_(options.image_max_width, 80, options.image_max_hz) {}

ViewerServer::~ViewerServer() { Stop(); }

std::string ViewerServer::url() const {
  const std::string host = options_.bind == "0.0.0.0" ? "127.0.0.1" : options_.bind;
  return "http://" + host + ":" + std::to_string(port_) + "/";
}

void ViewerServer::Start() {
  if (const std::string e = options_.Check(); !e.empty()) throw ConfigError(e);
  server_ = std::make_unique<httplib::Server>();
  server_->set_keep_alive_timeout(1);
  // httplib's default adds SO_REUSEPORT, which lets a second server share the port silently.
  server_->set_socket_options([](int sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, reinterpret_cast<const void*>(&yes), sizeof(yes));
  });  // Stop() waits for idle keep-alive connections at most this long
  AddRoutes();
  if (options_.port == 0) {
    port_ = server_->bind_to_any_port(options_.bind);
  } else {
    port_ = server_->bind_to_port(options_.bind, options_.port) ? options_.port : -1;
  }
  if (port_ <= 0)
    throw ConfigError("viewer: cannot listen on " + options_.bind + ":" + std::to_string(options_.port) +
                      " (port in use, or not an address of this machine; see --viewer-port, --viewer-bind)");
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // httplib's stop() does nothing before the listen loop runs: wait for it, so Stop() always ends it.
  for (int i = 0; i < 5000 && !server_->is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const std::string_view missing = MissingWebAssets();
  if (!missing.empty()) spdlog::warn("{}", missing);
}

void ViewerServer::Stop() {
  stopping_ = true;
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

void ViewerServer::AddRoutes() {
  server_->Get("/api/status", [this](const httplib::Request&, httplib::Response& res) {
    nlohmann::json j = {{"mode", live_ ? "live" : "offline"},
                        {"clients", clients_.load()},
                        {"frames_dropped", live_ ? live_->frames_dropped_total() : 0},
                        {"missing_assets", std::string(MissingWebAssets())}};
    if (live_) j["finished"] = live_->finished();
    res.set_content(j.dump(), "application/json");
  });
  if (live_) AddLiveRoutes();
  if (run_) AddOfflineRoutes();
  server_->Get(R"(/.*)", [](const httplib::Request& req, httplib::Response& res) {
    const WebAsset* a = FindWebAsset(req.path);
    if (!a) return SetText(res, 404, "viewer: no such file: " + req.path);
    res.set_content(a->data.data(), a->data.size(), std::string(a->content_type).c_str());
  });
}

void ViewerServer::AddLiveRoutes() {
  server_->Get("/api/events", [this](const httplib::Request&, httplib::Response& res) {
    if (++clients_ > options_.max_clients) {
      --clients_;
      return SetText(res, 503, "viewer: too many clients (at most " + std::to_string(options_.max_clients) + ")");
    }
    auto session = std::make_shared<StreamSession>();
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, session](size_t, httplib::DataSink& sink) {
          if (stopping_) return false;
          std::string out;
          if (!session->hello_sent) {
            out = SseEvent("hello", {{"mode", "live"}, {"missing_assets", std::string(MissingWebAssets())}});
            session->hello_sent = true;
          }
          if (out.empty()) live_->WaitForChange(session->cursor, std::chrono::milliseconds(250));
          const LiveDelta d = live_->TakeDelta(&session->cursor);
          if (!d.Empty()) out += FormatSseEvents(d, session->cursor);
          const auto now = std::chrono::steady_clock::now();
          if (out.empty() && now - session->last_write > std::chrono::milliseconds(options_.idle_keepalive_ms))
            out = ": idle\n\n";
          if (out.empty()) return true;
          session->last_write = now;
          return sink.write(out.data(), out.size());  // false: the client went away
        },
        [this](bool) { --clients_; });
  });
  server_->Get("/api/image.jpg", [this](const httplib::Request&, httplib::Response& res) {
    std::uint64_t version = 0;
    const cv::Mat image = live_->LatestImage(&version);
    if (image.empty()) return SetText(res, 404, "viewer: no image yet");
    std::uint64_t served = 0;
    const std::string jpeg = jpeg_.Get(image, version, &served);
    res.set_header("X-Frame-Version", std::to_string(served));
    res.set_header("Cache-Control", "no-store");
    res.set_content(jpeg, "image/jpeg");
  });
}

void ViewerServer::AddOfflineRoutes() {
  server_->Get("/api/run", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(run_->json().dump(), "application/json");
  });
  server_->Get("/api/map.ply", [this](const httplib::Request&, httplib::Response& res) {
    if (run_->map_ply().empty()) return SetText(res, 404, "viewer: the run has no map.ply");
    std::ifstream f(run_->map_ply(), std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    res.set_content(ss.str(), "application/octet-stream");
  });
  server_->Get("/api/image.jpg", [this](const httplib::Request& req, httplib::Response& res) {
    if (!run_->has_images()) return SetText(res, 404, "viewer: no dataset images (pass --dataset DIR)");
    double t = 0;
    try {
      t = std::stod(req.get_param_value("t"));
    } catch (const std::exception&) {
      return SetText(res, 400, "viewer: /api/image.jpg needs ?t=SECONDS");
    }
    Timestamp found = 0;
    const cv::Mat image = run_->ImageNear(FromSeconds(t), &found);
    if (image.empty()) return SetText(res, 404, "viewer: no image near t=" + std::to_string(t));
    res.set_header("X-Image-Time", std::to_string(ToSeconds(found)));
    res.set_content(EncodeJpeg(image, options_.image_max_width, 80), "image/jpeg");
  });
}

}  // namespace dkvins::viewer

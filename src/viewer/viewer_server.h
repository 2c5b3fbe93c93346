// The viewer's HTTP server (cpp-httplib, its own threads): the embedded page (web_assets.h) and
//   GET /api/status     {"mode": "live"|"offline", "clients", "frames_dropped", "missing_assets"}
//   GET /api/events     live: server-sent events (event_messages.h), one cursor per client
//   GET /api/image.jpg  live: newest left image, downscaled JPEG (header X-Frame-Version);
//                       offline: ?t=SECONDS, the dataset's left image nearest to t
//   GET /api/run        offline: the whole finished run (offline_run.h)
//   GET /api/map.ply    offline: OUT/map.ply when it exists
// Bound to 127.0.0.1 unless told otherwise (the viewer has no authentication: use SSH port
// forwarding to watch a remote robot). At most `max_clients` event streams at once (503 beyond).
#pragma once
#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "viewer/jpeg_frame.h"
#include "viewer/live_state.h"
#include "viewer/offline_run.h"

namespace httplib {
class Server;
}

namespace dkvins::viewer {

struct ViewerOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;          // 0: any free port (see ViewerServer::port)
  int max_clients = 4;      // concurrent event streams
  int image_max_width = 376;     // half of a 752-px EuRoC image: a cheap 2x area downscale
  double image_max_hz = 10;      // JPEG encodings per second at most (the image panel's rate)
  int idle_keepalive_ms = 5000;  // a comment line to idle streams this often
  std::string Check() const;     // "" when valid
};

class ViewerServer {
 public:
  ViewerServer(const ViewerOptions& options, std::shared_ptr<const LiveState> live);
  ViewerServer(const ViewerOptions& options, std::shared_ptr<const OfflineRun> run);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  // Binds and serves on a background thread; ConfigError naming the address when it cannot bind.
  void Start();
  void Stop();  // idempotent; ends every event stream
  int port() const { return port_; }
  std::string url() const;
  int clients() const { return clients_; }

 private:
  void AddRoutes();
  void AddLiveRoutes();
  void AddOfflineRoutes();

  ViewerOptions options_;
  std::shared_ptr<const LiveState> live_;
  std::shared_ptr<const OfflineRun> run_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  JpegCache jpeg_;
  std::atomic<int> clients_{0};
  std::atomic<bool> stopping_{false};
  int port_ = 0;
};

}  // namespace dkvins::viewer

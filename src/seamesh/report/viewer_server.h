#pragma once
// `seamesh view DIR`: a small static HTTP server for the viewer page and the
// files of one output folder (see viewer_site.h for the layout). It listens
// on 127.0.0.1 only, answers GET and HEAD, serves nothing outside DIR, and
// refuses requests whose Host header names another site (DNS rebinding).
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace seamesh {

struct ViewerServerOptions {
  std::string data_dir;           // the output folder to show (must exist)
  int port = 0;                   // 0: any free port, chosen by the kernel
  std::string host = "127.0.0.1"; // IPv4 address to bind; loopback by default
  // Throws Error naming the bad field (missing folder, port out of 0..65535).
  void check() const;
};

// One HTTP answer, before framing.
struct HttpResponse {
  int status = 200;
  std::string content_type;
  std::string body;
};

// The answer to `method target` for a folder, without sockets (the server
// calls this; tests call it directly). 405 for methods other than GET/HEAD,
// 403 for a target rejected by sanitize_request_path, 404 when nothing is
// there. HEAD gets the GET headers with an empty body at the framing stage.
HttpResponse answer_request(const std::string& data_dir, const std::string& method, const std::string& target);

class ViewerServer {
 public:
  // Binds and listens. Throws IoError when the port is taken or the socket fails.
  explicit ViewerServer(const ViewerServerOptions& options);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  int port() const { return port_; }
  // "http://127.0.0.1:PORT/"
  std::string url() const;

  // Serves until stop(); each connection is answered on its own thread.
  void run();
  // Makes run() return after the connections in flight. Async-signal-safe
  // (one write() to a pipe), so a SIGINT handler may call it.
  void stop();

 private:
  void handle_connection(int fd);
  // False when the request names a Host other than this server's address or localhost.
  bool host_allowed(const std::string& request) const;

  ViewerServerOptions options_;
  int listen_fd_ = -1;
  int wake_pipe_[2] = {-1, -1};
  int port_ = 0;
  struct Worker {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::vector<Worker> workers_;
};

}  // namespace seamesh

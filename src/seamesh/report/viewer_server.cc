#include "seamesh/report/viewer_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "seamesh/core/error.h"
#include "seamesh/report/viewer_assets.h"
#include "seamesh/report/viewer_site.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

constexpr size_t kMaxRequestHeaderBytes = 16 * 1024;

const char* status_text(int status) {
  switch (status) {
    case 200: return "OK";
    case 400: return "Bad Request";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 500: return "Internal Server Error";
    default: return "Error";
  }
}

HttpResponse text_response(int status, const std::string& text) {
  return {status, "text/plain; charset=utf-8", text + "\n"};
}

bool send_all(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

void ViewerServerOptions::check() const {
  std::error_code ec;
  if (!fs::is_directory(data_dir, ec)) throw Error("seamesh view: not a folder: " + data_dir);
  if (port < 0 || port > 65535) throw Error("seamesh view: --port must be in 0..65535, got " + std::to_string(port));
  in_addr addr{};
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1) throw Error("seamesh view: bad IPv4 address: " + host);
}

HttpResponse answer_request(const std::string& data_dir, const std::string& method, const std::string& target) {
  if (method != "GET" && method != "HEAD") return text_response(405, "only GET and HEAD are served");
  const auto rel = sanitize_request_path(target);
  if (!rel) return text_response(403, "forbidden path");
  if (rel->empty() || *rel == "index.html") {
    const EmbeddedFile* f = find_viewer_asset("index.html");
    if (!f) return text_response(500, "viewer assets missing from this build");
    return {200, mime_type_for("index.html"), std::string(reinterpret_cast<const char*>(f->data), f->size)};
  }
  // When served, the page fetches data/ itself; data.js only exists so that
  // one page works both served and from a static folder.
  if (*rel == "data.js") return {200, mime_type_for("data.js"), "window.SEAMESH_DATA = null;\n"};
  const std::string prefix = "data/";
  if (rel->compare(0, prefix.size(), prefix) == 0) {
    const std::string file = rel->substr(prefix.size());
    try {
      const auto files = list_output_files(data_dir);
      if (file == "manifest.json") return {200, mime_type_for(file), manifest_json(files)};
      // Only what the listing offers: this also keeps symlinks out of DIR and hidden files private.
      if (std::find(files.begin(), files.end(), file) == files.end()) return text_response(404, "not found: " + *rel);
      std::ifstream in(fs::path(data_dir) / file, std::ios::binary);
      if (!in) return text_response(404, "not found: " + *rel);
      std::ostringstream ss;
      ss << in.rdbuf();
      return {200, mime_type_for(file), ss.str()};
    } catch (const Error& e) {
      return text_response(500, e.what());
    }
  }
  if (const EmbeddedFile* f = find_viewer_asset(*rel))
    return {200, mime_type_for(*rel), std::string(reinterpret_cast<const char*>(f->data), f->size)};
  return text_response(404, "not found: " + *rel);
}

ViewerServer::ViewerServer(const ViewerServerOptions& options) : options_(options) {
  options_.check();
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw IoError(std::string("seamesh view: socket(): ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(options_.port));
  inet_pton(AF_INET, options_.host.c_str(), &addr.sin_addr);
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(listen_fd_, 64) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    throw IoError("seamesh view: cannot listen on " + options_.host + ":" + std::to_string(options_.port) + ": " + why);
  }
  socklen_t len = sizeof(addr);
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  if (::pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) {
    ::close(listen_fd_);
    throw IoError(std::string("seamesh view: pipe(): ") + std::strerror(errno));
  }
}

ViewerServer::~ViewerServer() {
  for (auto& w : workers_)
    if (w.thread.joinable()) w.thread.join();
  if (listen_fd_ >= 0) ::close(listen_fd_);
  for (int fd : wake_pipe_)
    if (fd >= 0) ::close(fd);
}

std::string ViewerServer::url() const { return "http://" + options_.host + ":" + std::to_string(port_) + "/"; }

void ViewerServer::stop() {
  const char c = 'x';
  [[maybe_unused]] ssize_t n = ::write(wake_pipe_[1], &c, 1);
}

void ViewerServer::run() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_pipe_[0], POLLIN, 0}};
    const int r = ::poll(fds, 2, 1000);
    if (r < 0 && errno != EINTR) throw IoError(std::string("seamesh view: poll(): ") + std::strerror(errno));
    if (fds[1].revents & POLLIN) break;
    // Reap finished connections so a long session does not accumulate threads.
    for (auto it = workers_.begin(); it != workers_.end();) {
      if (it->done->load()) {
        it->thread.join();
        it = workers_.erase(it);
      } else {
        ++it;
      }
    }
    if (r <= 0 || !(fds[0].revents & POLLIN)) continue;
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    auto done = std::make_shared<std::atomic<bool>>(false);
    workers_.push_back({std::thread([this, fd, done] {
                          handle_connection(fd);
                          done->store(true);
                        }),
                        done});
  }
  for (auto& w : workers_) w.thread.join();
  workers_.clear();
}

bool ViewerServer::host_allowed(const std::string& request) const {
  // A web page elsewhere could point a DNS name at 127.0.0.1 and read this
  // server from the browser (DNS rebinding); such requests carry its name.
  std::istringstream in(request);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line) && line != "\r" && !line.empty()) {
    if (line.size() < 5) continue;
    std::string name = line.substr(0, 5);
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (name != "host:") continue;
    std::string value = line.substr(5);
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t\r") + 1);
    const std::string port = ":" + std::to_string(port_);
    return value == options_.host + port || value == "localhost" + port || value == options_.host ||
           value == "localhost";
  }
  return true;  // HTTP/1.0 clients may send no Host
}

void ViewerServer::handle_connection(int fd) {
  // A browser may open a connection it never uses (preconnect): bound the wait.
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  std::string request;
  char buf[4096];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < kMaxRequestHeaderBytes) {
    const ssize_t n = ::recv(fd, buf, sizeof(buf), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    request.append(buf, static_cast<size_t>(n));
  }
  if (request.find("\r\n\r\n") == std::string::npos) {
    ::close(fd);
    return;
  }
  std::istringstream line(request.substr(0, request.find("\r\n")));
  std::string method, target, version;
  line >> method >> target >> version;
  HttpResponse resp;
  if (version.rfind("HTTP/1.", 0) != 0)
    resp = text_response(400, "bad request line");
  else if (!host_allowed(request))
    resp = text_response(403, "unexpected Host header");
  else
    resp = answer_request(options_.data_dir, method, target);
  std::string head = "HTTP/1.1 " + std::to_string(resp.status) + " " + status_text(resp.status) + "\r\n";
  head += "Content-Type: " + resp.content_type + "\r\n";
  head += "Content-Length: " + std::to_string(resp.body.size()) + "\r\n";
  head += "Cache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n";
  if (resp.status == 405) head += "Allow: GET, HEAD\r\n";
  head += "\r\n";
  if (send_all(fd, head.data(), head.size()) && method != "HEAD") send_all(fd, resp.body.data(), resp.body.size());
  ::shutdown(fd, SHUT_WR);
  ::close(fd);
}

}  // namespace seamesh

#include "seamesh/report/viewer_server.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

std::string make_output_dir() {
  const std::string dir = testing::make_temp_dir("viewer_server");
  std::ofstream(dir + "/scene.glb", std::ios::binary) << "glTFbytes";
  std::ofstream(dir + "/summary.json") << "{\"frames\": 3}";
  std::ofstream(dir + "/.secret") << "no";
  return dir;
}

TEST(AnswerRequest, RoutesAssetsDataAndManifest) {
  const std::string dir = make_output_dir();
  auto r = answer_request(dir, "GET", "/");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/html; charset=utf-8");
  EXPECT_NE(r.body.find("viewer.js"), std::string::npos);
  r = answer_request(dir, "GET", "/viewer.js");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/javascript; charset=utf-8");
  r = answer_request(dir, "GET", "/data.js");
  EXPECT_EQ(r.body, "window.SEAMESH_DATA = null;\n");
  r = answer_request(dir, "GET", "/data/scene.glb");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "model/gltf-binary");
  EXPECT_EQ(r.body, "glTFbytes");
  r = answer_request(dir, "GET", "/data/manifest.json");
  EXPECT_EQ(nlohmann::json::parse(r.body)["files"], nlohmann::json({"scene.glb", "summary.json"}));
}

TEST(AnswerRequest, RejectsTraversalMethodsAndMissingFiles) {
  const std::string dir = make_output_dir();
  EXPECT_EQ(answer_request(dir, "GET", "/data/../../../etc/passwd").status, 403);
  EXPECT_EQ(answer_request(dir, "GET", "/data/%2e%2e/%2e%2e/etc/passwd").status, 403);
  EXPECT_EQ(answer_request(dir, "GET", "/data/.secret").status, 404);
  EXPECT_EQ(answer_request(dir, "GET", "/data/missing.glb").status, 404);
  EXPECT_EQ(answer_request(dir, "GET", "/nothing.js").status, 404);
  EXPECT_EQ(answer_request(dir, "POST", "/").status, 405);
}

// A raw HTTP exchange over a socket; returns the whole response.
std::string http(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return "";
  }
  ::send(fd, request.data(), request.size(), 0);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof(buf), 0)) > 0;) out.append(buf, static_cast<size_t>(n));
  ::close(fd);
  return out;
}

TEST(ViewerServer, ServesOverLoopbackOnAFreePort) {
  ViewerServerOptions o;
  o.data_dir = make_output_dir();
  ViewerServer server(o);
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  std::thread t([&] { server.run(); });
  // A connection that never sends must not block the others.
  const int idle = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(server.port()));
  inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  ASSERT_EQ(::connect(idle, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);

  const std::string host = "Host: 127.0.0.1:" + std::to_string(server.port()) + "\r\n";
  const std::string glb = http(server.port(), "GET /data/scene.glb HTTP/1.1\r\n" + host + "\r\n");
  EXPECT_EQ(glb.rfind("HTTP/1.1 200 OK\r\n", 0), 0u);
  EXPECT_NE(glb.find("Content-Type: model/gltf-binary\r\n"), std::string::npos);
  EXPECT_NE(glb.find("Content-Length: 9\r\n"), std::string::npos);
  EXPECT_EQ(glb.substr(glb.size() - 9), "glTFbytes");
  const std::string head = http(server.port(), "HEAD /data/scene.glb HTTP/1.1\r\n\r\n");
  EXPECT_NE(head.find("Content-Length: 9\r\n"), std::string::npos);
  EXPECT_EQ(head.substr(head.size() - 4), "\r\n\r\n");
  EXPECT_EQ(http(server.port(), "GET /../x HTTP/1.1\r\n\r\n").rfind("HTTP/1.1 403", 0), 0u);
  EXPECT_EQ(http(server.port(), "GET / HTTP/1.1\r\nhost: evil.example:" + std::to_string(server.port()) + "\r\n\r\n")
                .rfind("HTTP/1.1 403", 0),
            0u);
  EXPECT_EQ(http(server.port(), "GET / HTTP/1.1\r\nHost: localhost:" + std::to_string(server.port()) + "\r\n\r\n")
                .rfind("HTTP/1.1 200", 0),
            0u);
  EXPECT_EQ(http(server.port(), "GET / FTP/9\r\n\r\n").rfind("HTTP/1.1 400", 0), 0u);
  ::close(idle);
  server.stop();
  t.join();
}

TEST(ViewerServer, TakenPortIsAnIoError) {
  ViewerServerOptions o;
  o.data_dir = make_output_dir();
  ViewerServer first(o);
  o.port = first.port();
  EXPECT_THROW(ViewerServer second(o), IoError);
}

TEST(ViewerServerOptions, CheckNamesTheProblem) {
  ViewerServerOptions o;
  o.data_dir = "/no/such/folder";
  EXPECT_THROW(o.check(), Error);
  o.data_dir = make_output_dir();
  o.port = 70000;
  EXPECT_THROW(o.check(), Error);
  o.port = 0;
  o.host = "localhost-ish";
  EXPECT_THROW(o.check(), Error);
}

}  // namespace
}  // namespace seamesh

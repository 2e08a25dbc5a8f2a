#include "seamesh/report/viewer_site.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/report/base64.h"
#include "seamesh/report/viewer_assets.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string make_output_dir() {
  const std::string dir = testing::make_temp_dir("viewer_site");
  fs::create_directories(dir + "/previews");
  std::ofstream(dir + "/scene.glb", std::ios::binary) << std::string("glTF\x02\0\0\0", 8);
  std::ofstream(dir + "/trajectory.tum") << "1 0 0 0 0 0 0 1\n";
  std::ofstream(dir + "/report.html") << "<html></html>";
  std::ofstream(dir + "/.hidden") << "secret";
  std::ofstream(dir + "/previews/a.png") << "png";
  fs::create_directories(dir + "/sub");
  std::ofstream(dir + "/sub/deep.txt") << "not listed";
  return dir;
}

TEST(MimeType, CommonTypes) {
  EXPECT_EQ(mime_type_for("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(mime_type_for("viewer.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(mime_type_for("viewer.css"), "text/css; charset=utf-8");
  EXPECT_EQ(mime_type_for("scene.glb"), "model/gltf-binary");
  EXPECT_EQ(mime_type_for("a/B.PNG"), "image/png");
  EXPECT_EQ(mime_type_for("summary.json"), "application/json");
  EXPECT_EQ(mime_type_for("timings.csv"), "text/csv; charset=utf-8");
  EXPECT_EQ(mime_type_for("noext"), "application/octet-stream");
}

TEST(SanitizeRequestPath, AcceptsNormalPaths) {
  EXPECT_EQ(sanitize_request_path("/"), "");
  EXPECT_EQ(sanitize_request_path("/index.html?x=1#y"), "index.html");
  EXPECT_EQ(sanitize_request_path("/data//previews/a%20b.png"), "data/previews/a b.png");
}

TEST(SanitizeRequestPath, RejectsTraversalAndJunk) {
  for (const char* t : {"/../etc/passwd", "/data/../../x", "/data/%2e%2e/x", "/data/%2E%2E%2Fx", "/./a", "/a\\..\\b",
                        "/a%5c..%5cb", "/a%00b", "/a%zz", "/a%2", "relative", "", "/a\nb"})
    EXPECT_FALSE(sanitize_request_path(t).has_value()) << t;
}

TEST(ListOutputFiles, TopLevelAndPreviewsOnly) {
  const std::string dir = make_output_dir();
  const auto files = list_output_files(dir);
  EXPECT_EQ(files, (std::vector<std::string>{"previews/a.png", "report.html", "scene.glb", "trajectory.tum"}));
  EXPECT_THROW(list_output_files(dir + "/missing"), IoError);
}

TEST(ListOutputFiles, SymlinkLeavingTheFolderIsNotListed) {
  const std::string dir = make_output_dir();
  const std::string outside = testing::make_temp_dir("viewer_outside");
  std::ofstream(outside + "/secret.txt") << "secret";
  fs::create_symlink(outside + "/secret.txt", dir + "/link.txt");
  const auto files = list_output_files(dir);
  EXPECT_EQ(std::count(files.begin(), files.end(), "link.txt"), 0);
}

TEST(ManifestJson, ListsTheFiles) {
  const auto j = nlohmann::json::parse(manifest_json({"a.glb", "b \"q\".tum"}));
  EXPECT_EQ(j["files"].size(), 2u);
  EXPECT_EQ(j["files"][1], "b \"q\".tum");
}

TEST(ViewerAssets, EmbeddedAtBuildTime) {
  const EmbeddedFile* index = find_viewer_asset("index.html");
  ASSERT_NE(index, nullptr);
  const std::string html(reinterpret_cast<const char*>(index->data), index->size);
  EXPECT_NE(html.find("viewer.js"), std::string::npos);
  EXPECT_NE(html.find("data.js"), std::string::npos);
  const EmbeddedFile* js = find_viewer_asset("viewer.js");
  ASSERT_NE(js, nullptr);
  EXPECT_GT(js->size, 100000u);  // three.js is bundled in
  EXPECT_EQ(find_viewer_asset("nope.js"), nullptr);
}

TEST(StaticViewer, SelfContainedFolder) {
  const std::string dir = make_output_dir();
  const std::string out = testing::make_temp_dir("viewer_static") + "/site";
  write_static_viewer(dir, out);
  for (const char* f : {"index.html", "viewer.js", "viewer.css", "data.js", "data/manifest.json", "data/scene.glb",
                        "data/report.html", "data/previews/a.png", "data/trajectory.tum"})
    EXPECT_TRUE(fs::is_regular_file(fs::path(out) / f)) << f;
  EXPECT_FALSE(fs::exists(fs::path(out) / "data/.hidden"));
  EXPECT_EQ(slurp(fs::path(out) / "data/scene.glb"), slurp(fs::path(dir) / "scene.glb"));
  const std::string data_js = slurp(fs::path(out) / "data.js");
  EXPECT_NE(data_js.find("window.SEAMESH_DATA = {"), std::string::npos);
  EXPECT_NE(data_js.find("\"scene.glb\": \"Z2xURgIAAAA=\""), std::string::npos);  // base64 of the 8 bytes
  EXPECT_NE(data_js.find("\"trajectory.tum\": \""), std::string::npos);
  EXPECT_EQ(data_js.find("\"report.html\": \""), std::string::npos);  // linked, not embedded
  EXPECT_NE(data_js.find("\"previews/a.png\""), std::string::npos);   // but listed in the manifest
  EXPECT_THROW(write_static_viewer(dir, dir), IoError);
}

// A run with loop closing: the page draws the trajectory as tracked and the
// loop edges of summary.json, so a static folder must embed both.
TEST(StaticViewer, EmbedsTheOnlineTrajectoryAndTheSummaryWithLoopEdges) {
  const std::string dir = make_output_dir();
  std::ofstream(dir + "/trajectory_online.tum") << "1 0.5 0 0 0 0 0 1\n";
  std::ofstream(dir + "/summary.json")
      << R"({"loop_closing": {"enabled": true, "loops": 1, "merges": 0, "closures": [{"kind": "loop",
            "query_position": [1, 0, 0], "match_position": [0, 0, 0]}]}})";
  const auto files = list_output_files(dir);
  const std::string data_js = static_data_js(dir, files);
  EXPECT_NE(data_js.find("\"trajectory_online.tum\": \""), std::string::npos);
  EXPECT_NE(data_js.find("\"summary.json\": \""), std::string::npos);
  // The embedded summary is the file itself: decode it back and find the closure.
  const size_t at = data_js.find("\"summary.json\": \"") + std::string("\"summary.json\": \"").size();
  const std::string b64 = data_js.substr(at, data_js.find('"', at) - at);
  EXPECT_EQ(b64, base64_encode(slurp(fs::path(dir) / "summary.json")));
}

}  // namespace
}  // namespace seamesh

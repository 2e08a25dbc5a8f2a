#include "seamesh/render/rasterizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "seamesh/core/error.h"
#include "seamesh/core/rolling_shutter.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

// 64x48 camera, fx = fy = 100, principal point at the image centre.
PinholeCamera small_camera() { return PinholeCamera(64, 48, 100, 100, 31.5, 23.5); }

// A quad in the plane z = z_m of the world (= camera at identity), x in
// [x0, x1], y in [y0, y1], two triangles sharing the diagonal, UVs spanning
// the page, v down like y.
TexturedMesh quad(double x0, double x1, double y0, double y1, double z_m, const cv::Mat& page) {
  TexturedMesh m;
  m.positions = {{(float)x0, (float)y0, (float)z_m}, {(float)x1, (float)y0, (float)z_m},
                 {(float)x1, (float)y1, (float)z_m}, {(float)x0, (float)y1, (float)z_m}};
  // Counter-clockwise seen from the camera at the origin: normal towards -z.
  m.faces = {{0, 2, 1}, {0, 3, 2}};
  m.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
  if (!page.empty()) {
    m.pages = {page};
    m.face_page = {0, 0};
    const Eigen::Vector2f uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    m.face_uvs = {{uv[0], uv[2], uv[1]}, {uv[0], uv[3], uv[2]}};
  }
  return m;
}

// 64x64 texture, quadrants: top-left red, top-right green, bottom-left blue,
// bottom-right white (BGR).
cv::Mat quadrant_texture() {
  cv::Mat t(64, 64, CV_8UC3);
  t(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar(0, 0, 255));
  t(cv::Rect(32, 0, 32, 32)).setTo(cv::Scalar(0, 255, 0));
  t(cv::Rect(0, 32, 32, 32)).setTo(cv::Scalar(255, 0, 0));
  t(cv::Rect(32, 32, 32, 32)).setTo(cv::Scalar(255, 255, 255));
  return t;
}

void expect_color(const cv::Mat& img, int x, int y, cv::Vec3b want, int tol = 3) {
  const cv::Vec3b got = img.at<cv::Vec3b>(y, x);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(got[c], want[c], tol) << "pixel (" << x << "," << y << ") channel " << c;
}

TEST(Rasterizer, KnownQuadColoursDepthAndExactCoverage) {
  // x in [-0.5, 0.5] at z = 2 projects to u in [6.5, 56.5]: pixel centres 7..56
  // (50 columns); y in [-0.3, 0.3] to v in [8.5, 38.5]: rows 9..38 (30 rows).
  const TexturedMesh m = quad(-0.5, 0.5, -0.3, 0.3, 2.0, quadrant_texture());
  RenderOptions o;
  o.background_bgr = {10, 20, 30};
  const RenderResult r = render_mesh(m, small_camera(), Pose::Identity(), o);
  ASSERT_EQ(r.color.type(), CV_8UC3);
  ASSERT_EQ(r.depth_m.type(), CV_32F);
  ASSERT_EQ(r.mask.type(), CV_8U);
  ASSERT_EQ(r.face_id.type(), CV_32S);
  EXPECT_EQ(cv::countNonZero(r.mask), 50 * 30);  // the shared diagonal neither doubles nor drops pixels
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool inside = x >= 7 && x <= 56 && y >= 9 && y <= 38;
      ASSERT_EQ(r.mask.at<uint8_t>(y, x) == 255, inside) << x << "," << y;
      if (inside) {
        EXPECT_NEAR(r.depth_m.at<float>(y, x), 2.0f, 1e-5f);
        EXPECT_TRUE(r.face_id.at<int>(y, x) == 0 || r.face_id.at<int>(y, x) == 1);
      } else {
        EXPECT_TRUE(std::isnan(r.depth_m.at<float>(y, x)));
        EXPECT_EQ(r.face_id.at<int>(y, x), -1);
        expect_color(r.color, x, y, {10, 20, 30}, 0);
      }
    }
  // Quadrant centres.
  expect_color(r.color, 15, 15, {0, 0, 255});
  expect_color(r.color, 48, 15, {0, 255, 0});
  expect_color(r.color, 15, 32, {255, 0, 0});
  expect_color(r.color, 48, 32, {255, 255, 255});
  // The diagonal (0,0)-(1,1) splits faces: above-right is face 0, below-left face 1.
  EXPECT_EQ(r.face_id.at<int>(12, 50), 0);
  EXPECT_EQ(r.face_id.at<int>(35, 10), 1);
}

TEST(Rasterizer, VertexColoursWithoutTexture) {
  const TexturedMesh m = quad(-0.5, 0.5, -0.3, 0.3, 2.0, cv::Mat());
  const RenderResult r = render_mesh(m, small_camera(), Pose::Identity());
  // Near the corners the colour is that corner's vertex colour (RGB -> BGR).
  expect_color(r.color, 7, 9, {0, 0, 255}, 12);    // vertex 0 red
  expect_color(r.color, 56, 9, {0, 255, 0}, 12);   // vertex 1 green
  expect_color(r.color, 56, 38, {255, 0, 0}, 12);  // vertex 2 blue
  expect_color(r.color, 7, 38, {255, 255, 255}, 12);
}

TEST(Rasterizer, PerspectiveCorrectUvOnTiltedPlane) {
  // A plane through (0,0,2) tilted 60 degrees about x, textured with a
  // gradient whose red = u and green = v; with bilinear filtering (exact on
  // a linear ramp) the rendered colour reads back the UV at each pixel, which
  // must equal the UV of the analytic ray-plane intersection. Affine
  // interpolation would be off by up to ~0.1 here.
  cv::Mat tex(256, 256, CV_8UC3);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) tex.at<cv::Vec3b>(y, x) = cv::Vec3b(0, (uchar)y, (uchar)x);
  const double ang = 60.0 * M_PI / 180.0;
  const Eigen::Vector3d origin(0, 0, 2), ex(1, 0, 0), ey(0, std::cos(ang), std::sin(ang));
  const double s = 1.6;  // side length, metres
  auto corner = [&](double a, double b) { return (origin + (a - 0.5) * s * ex + (b - 0.5) * s * ey).cast<float>(); };
  TexturedMesh m;
  m.positions = {corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)};
  m.faces = {{0, 2, 1}, {0, 3, 2}};
  m.pages = {tex};
  m.face_page = {0, 0};
  // Texel centres: u = (x + 0.5) / 256; map the quad to [0.5/256, 255.5/256]
  // so the ramp never clamps.
  auto uvc = [](double a) { return (float)((0.5 + a * 255.0) / 256.0); };
  const Eigen::Vector2f uv[4] = {{uvc(0), uvc(0)}, {uvc(1), uvc(0)}, {uvc(1), uvc(1)}, {uvc(0), uvc(1)}};
  m.face_uvs = {{uv[0], uv[2], uv[1]}, {uv[0], uv[3], uv[2]}};
  RenderOptions o;
  o.mipmaps = false;
  const PinholeCamera cam(160, 120, 120, 120, 79.5, 59.5);
  const RenderResult r = render_mesh(m, cam, Pose::Identity(), o);
  const Eigen::Vector3d n = ex.cross(ey);
  int checked = 0;
  double max_err = 0;
  for (int y = 0; y < 120; y += 3)
    for (int x = 0; x < 160; x += 3) {
      if (!r.mask.at<uint8_t>(y, x)) continue;
      const Eigen::Vector3d d((x - 79.5) / 120.0, (y - 59.5) / 120.0, 1.0);
      const double t = n.dot(origin) / n.dot(d);
      const Eigen::Vector3d p = t * d;
      EXPECT_NEAR(r.depth_m.at<float>(y, x), p.z(), 1e-4 * p.z());
      const double a = (p - origin).dot(ex) / s + 0.5, b = (p - origin).dot(ey) / s + 0.5;
      const cv::Vec3b c = r.color.at<cv::Vec3b>(y, x);
      max_err = std::max({max_err, std::abs(c[2] - a * 255.0), std::abs(c[1] - b * 255.0)});
      ++checked;
    }
  EXPECT_GT(checked, 500);
  EXPECT_LT(max_err, 1.6) << "UV error in texels of a 256 ramp";
}

TEST(Rasterizer, DepthTestKeepsNearestWhateverTheOrder) {
  for (int order = 0; order < 2; ++order) {
    TexturedMesh m;
    // Two overlapping squares: near one at z = 2 (x < 0.2), far one at z = 3 (x > -0.2).
    auto add_square = [&](double x0, double x1, double z) {
      const int b = (int)m.positions.size();
      m.positions.push_back({(float)(x0 * z), (float)(-0.2 * z), (float)z});
      m.positions.push_back({(float)(x1 * z), (float)(-0.2 * z), (float)z});
      m.positions.push_back({(float)(x1 * z), (float)(0.2 * z), (float)z});
      m.positions.push_back({(float)(x0 * z), (float)(0.2 * z), (float)z});
      m.faces.push_back({b, b + 2, b + 1});
      m.faces.push_back({b, b + 3, b + 2});
    };
    if (order == 0) {
      add_square(-0.3, 0.1, 2.0);
      add_square(-0.1, 0.3, 3.0);
    } else {
      add_square(-0.1, 0.3, 3.0);
      add_square(-0.3, 0.1, 2.0);
    }
    const int near_first = order == 0 ? 0 : 2;
    RenderOptions o;
    o.color_source = RenderOptions::ColorSource::kNone;
    const RenderResult r = render_mesh(m, small_camera(), Pose::Identity(), o);
    EXPECT_TRUE(r.color.empty());
    // Normalised x = (u - 31.5) / 100: u = 31 -> -0.005 (overlap), u = 10 -> near only, u = 55 -> far only.
    EXPECT_NEAR(r.depth_m.at<float>(24, 31), 2.0f, 1e-5f) << "order " << order;
    EXPECT_EQ(r.face_id.at<int>(24, 31) / 2, near_first / 2);
    EXPECT_NEAR(r.depth_m.at<float>(24, 10), 2.0f, 1e-5f);
    EXPECT_NEAR(r.depth_m.at<float>(24, 55), 3.0f, 1e-5f);
    EXPECT_EQ(r.face_id.at<int>(24, 55) / 2, (near_first / 2) ^ 1);
  }
}

TEST(Rasterizer, CameraPoseMovesTheImage) {
  // The same quad seen from a camera moved 1 m back (world z = -1) is at depth 3.
  const TexturedMesh m = quad(-0.5, 0.5, -0.3, 0.3, 2.0, quadrant_texture());
  Pose T_world_cam = Pose::Identity();
  T_world_cam.translation() = Eigen::Vector3d(0, 0, -1);
  const RenderResult r = render_mesh(m, small_camera(), T_world_cam);
  EXPECT_NEAR(r.depth_m.at<float>(24, 32), 3.0f, 1e-5f);
  // Width 1 m at 3 m: u in [31.5 - 16.67, 31.5 + 16.67] -> 34 columns (15..48).
  int cols = 0;
  for (int x = 0; x < 64; ++x) cols += r.mask.at<uint8_t>(24, x) ? 1 : 0;
  EXPECT_EQ(cols, 34);
  // Rotating the camera 180 degrees about y puts the quad behind it: empty image.
  Pose T_back = Pose::Identity();
  T_back.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_EQ(cv::countNonZero(render_mesh(m, small_camera(), T_back).mask), 0);
}

TEST(Rasterizer, TrianglePartlyBehindCameraIsClipped) {
  // A floor plane y = 0.5 in front of and behind the camera: one vertex at
  // z = -2 (behind), two at z = 4.
  TexturedMesh m;
  m.positions = {{0.0f, 0.5f, -2.0f}, {-3.0f, 0.5f, 4.0f}, {3.0f, 0.5f, 4.0f}};
  m.faces = {{0, 1, 2}};
  RenderOptions o;
  o.near_m = 0.1;
  const RenderResult r = render_mesh(m, small_camera(), Pose::Identity(), o);
  EXPECT_GT(r.triangles_drawn, 0u);
  int covered = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      if (!r.mask.at<uint8_t>(y, x)) continue;
      ++covered;
      // Every covered pixel is on the plane: z = 0.5 * fy / (v - cy).
      ASSERT_GT(y, 23.5);
      const float z = r.depth_m.at<float>(y, x);
      EXPECT_NEAR(z, 0.5 * 100.0 / (y - 23.5), 1e-4 * z);
      EXPECT_GE(z, 0.1f - 1e-6f);
    }
  EXPECT_GT(covered, 200);  // the whole lower half shows floor up to the far edge at z = 4
  // Rows just below the horizon (z ~ 4 at v = 36) have floor, the bottom row (z ~ 2.1) too.
  EXPECT_EQ(r.mask.at<uint8_t>(47, 32), 255);
  EXPECT_EQ(r.mask.at<uint8_t>(20, 32), 0);  // above the horizon

  // Entirely behind: nothing drawn.
  TexturedMesh behind;
  behind.positions = {{0, 0, -1}, {1, 0, -1}, {0, 1, -1}};
  behind.faces = {{0, 1, 2}};
  const RenderResult rb = render_mesh(behind, small_camera(), Pose::Identity());
  EXPECT_EQ(cv::countNonZero(rb.mask), 0);
  EXPECT_EQ(rb.triangles_drawn, 0u);
}

TEST(Rasterizer, BackfaceCullingIsOptional) {
  TexturedMesh m = quad(-0.5, 0.5, -0.3, 0.3, 2.0, cv::Mat());
  for (auto& f : m.faces) std::swap(f[1], f[2]);  // now facing away from the camera
  EXPECT_EQ(cv::countNonZero(render_mesh(m, small_camera(), Pose::Identity()).mask), 1500);
  RenderOptions o;
  o.cull_backfaces = true;
  EXPECT_EQ(cv::countNonZero(render_mesh(m, small_camera(), Pose::Identity(), o).mask), 0);
  const TexturedMesh front = quad(-0.5, 0.5, -0.3, 0.3, 2.0, cv::Mat());
  EXPECT_EQ(cv::countNonZero(render_mesh(front, small_camera(), Pose::Identity(), o).mask), 1500);
}

TEST(Rasterizer, JitteredGridHasNoGapsOrCracks) {
  // A plane of 20x20 jittered cells spanning more than the view: every pixel
  // must be covered (a crack between two triangles would leave a hole).
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jit(-0.02f, 0.02f);
  TexturedMesh m;
  const int n = 21;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const bool border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
      m.positions.push_back({-1.0f + 0.1f * i + (border ? 0 : jit(rng)), -1.0f + 0.1f * j + (border ? 0 : jit(rng)),
                             2.0f + jit(rng) * 5});
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      m.faces.push_back({a, a + n + 1, a + 1});
      m.faces.push_back({a, a + n, a + n + 1});
    }
  const RenderResult r = render_mesh(m, small_camera(), Pose::Identity());
  EXPECT_EQ(cv::countNonZero(r.mask), 64 * 48);
}

TEST(Rasterizer, RejectsInconsistentMesh) {
  TexturedMesh m = quad(-0.5, 0.5, -0.3, 0.3, 2.0, quadrant_texture());
  TexturedMesh bad_index = m;
  bad_index.faces[1][2] = 9;
  EXPECT_THROW(MeshRenderer{bad_index}, Error);
  TexturedMesh bad_uvs = m;
  bad_uvs.face_uvs.pop_back();
  EXPECT_THROW(MeshRenderer{bad_uvs}, Error);
  TexturedMesh bad_page = m;
  bad_page.face_page[0] = 3;
  EXPECT_THROW(MeshRenderer{bad_page}, Error);
  TexturedMesh bad_colors = m;
  bad_colors.colors.pop_back();
  EXPECT_THROW(MeshRenderer{bad_colors}, Error);
  RenderOptions o;
  o.near_m = 0;
  EXPECT_THROW(MeshRenderer(m, o), Error);
  // An empty mesh renders an empty view.
  const RenderResult r = render_mesh(TexturedMesh{}, small_camera(), Pose::Identity());
  EXPECT_EQ(cv::countNonZero(r.mask), 0);
  EXPECT_EQ(r.color.size(), cv::Size(64, 48));
}

TEST(Rasterizer, MipmapsAverageAFineCheckerSeenFromAfar) {
  // A 1-texel checker, minified ~8x: without mip-maps pixels alias to black
  // or white; with them they are close to the mean grey.
  cv::Mat checker(512, 512, CV_8UC3);
  for (int y = 0; y < 512; ++y)
    for (int x = 0; x < 512; ++x) checker.at<cv::Vec3b>(y, x) = ((x + y) & 1) ? cv::Vec3b(255, 255, 255) : cv::Vec3b(0, 0, 0);
  const TexturedMesh m = quad(-1.6, 1.6, -1.2, 1.2, 5.0, checker);  // 512 texels over ~64 pixels
  const RenderResult r = render_mesh(m, small_camera(), Pose::Identity());
  cv::Scalar mean, stddev;
  cv::meanStdDev(r.color(cv::Rect(10, 10, 40, 28)), mean, stddev);
  EXPECT_NEAR(mean[0], 127.5, 12);
  EXPECT_LT(stddev[0], 12);
}

TEST(Rasterizer, MeshRendererIsReusableAcrossViews) {
  const TexturedMesh m = quad(-0.5, 0.5, -0.3, 0.3, 2.0, quadrant_texture());
  const MeshRenderer renderer(m);
  const RenderResult a = renderer.render(small_camera(), Pose::Identity());
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(0.1, 0, 0);
  const RenderResult b = renderer.render(small_camera(), T);
  // Moving the camera right by 0.1 m moves the image left by 100 * 0.1 / 2 = 5 px.
  EXPECT_EQ(cv::countNonZero(a.mask), cv::countNonZero(b.mask));
  EXPECT_EQ(b.mask.at<uint8_t>(20, 51), 255);
  EXPECT_EQ(b.mask.at<uint8_t>(20, 52), 0);
  EXPECT_EQ(a.mask.at<uint8_t>(20, 56), 255);
  EXPECT_EQ(a.mask.at<uint8_t>(20, 57), 0);
}

TEST(Preview, FramesTheWholeMeshFromAbove) {
  // A 4 m x 2 m floor (z-up world), faces counter-clockwise seen from +z.
  TexturedMesh m;
  const int nx = 41, ny = 21;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.positions.push_back({-2.0f + 0.1f * i, -1.0f + 0.1f * j, 0.05f * std::sin(3.0f * i * 0.1f)});
      m.colors.push_back({(uint8_t)(i * 6), (uint8_t)(j * 12), 100});
    }
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i;
      m.faces.push_back({a, a + 1, a + nx + 1});
      m.faces.push_back({a, a + nx + 1, a + nx});
    }
  const PreviewCamera pc = choose_preview_camera(m, 320, 240);
  // The camera is above the floor (up = +z from the normals), looking down at it.
  EXPECT_GT(pc.T_world_cam.translation().z(), 0.5);
  const Eigen::Vector3d view_dir = pc.T_world_cam.linear().col(2);
  EXPECT_LT(view_dir.z(), -0.5);
  const RenderResult r = render_preview(m, 320, 240);
  EXPECT_EQ(r.color.size(), cv::Size(320, 240));
  EXPECT_EQ(r.mask.at<uint8_t>(120, 160), 255);
  // The whole mesh fits: the image border is background.
  EXPECT_EQ(cv::countNonZero(r.mask.row(0)), 0);
  EXPECT_EQ(cv::countNonZero(r.mask.row(239)), 0);
  EXPECT_EQ(cv::countNonZero(r.mask.col(0)), 0);
  EXPECT_EQ(cv::countNonZero(r.mask.col(319)), 0);
  EXPECT_GT(cv::countNonZero(r.mask), 320 * 240 / 10);
  EXPECT_THROW(choose_preview_camera(TexturedMesh{}, 320, 240), Error);
}

// The floor of FramesTheWholeMeshFromAbove, w x h metres centred on (cx, cy).
TexturedMesh floor_mesh(double w, double h, double cx, double cy) {
  TexturedMesh m;
  const int nx = 41, ny = 21;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.positions.push_back({(float)(cx + w * (i / 40.0 - 0.5)), (float)(cy + h * (j / 20.0 - 0.5)),
                             0.05f * std::sin(3.0f * i * 0.1f)});
      m.colors.push_back({(uint8_t)(i * 6), (uint8_t)(j * 12), 100});
    }
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i;
      m.faces.push_back({a, a + 1, a + nx + 1});
      m.faces.push_back({a, a + nx + 1, a + nx});
    }
  return m;
}

// Bounding box of the covered pixels as fractions of the image: width, height.
std::pair<double, double> covered_fraction(const cv::Mat& mask) {
  const cv::Rect box = cv::boundingRect(mask);
  return {box.width / (double)mask.cols, box.height / (double)mask.rows};
}

TEST(Preview, FromAboveFillsTheImageAlongTheTighterAxis) {
  // Far off the origin, as a survey's mesh is: framing must follow the mesh.
  const TexturedMesh m = floor_mesh(8.0, 2.0, 30.0, -12.0);
  const PreviewCamera pc = preview_camera_from_above(m, 800, 600);
  EXPECT_LT(pc.T_world_cam.linear().col(2).z(), -0.99);  // straight down
  const RenderResult r = MeshRenderer(m).render(pc.camera, pc.T_world_cam);
  const auto [fw, fh] = covered_fraction(r.mask);
  // margin 1.1: the long side spans about 1/1.1 of the width, and nothing is cut.
  EXPECT_GT(fw, 0.85);
  EXPECT_LT(fw, 0.95);
  EXPECT_GT(fh, 0.15);
  EXPECT_EQ(cv::countNonZero(r.mask.col(0)) + cv::countNonZero(r.mask.col(799)), 0);
  // The old fixed orbit leaves most of the frame empty for such a strip.
  const RenderResult orbit = render_preview(m, 800, 600);
  EXPECT_GT(fw, covered_fraction(orbit.mask).first + 0.2);
}

TEST(Preview, FramedFromAKeyframesOrientationKeepsItAndShowsTheWholeMesh) {
  const TexturedMesh m = floor_mesh(4.0, 3.0, 2.0, 1.0);
  // A camera looking forward-down at 50 degrees onto the z-up floor.
  Eigen::Matrix3d R;
  const double t = 50.0 * M_PI / 180.0;
  R.col(0) = Eigen::Vector3d(1, 0, 0);
  R.col(2) = Eigen::Vector3d(0, std::cos(t), -std::sin(t));
  R.col(1) = R.col(2).cross(R.col(0));
  const PreviewCamera pc = frame_mesh_camera(m, R, 800, 600);
  EXPECT_LT((pc.T_world_cam.linear() - R).norm(), 1e-9);
  const RenderResult r = MeshRenderer(m).render(pc.camera, pc.T_world_cam);
  const auto [fw, fh] = covered_fraction(r.mask);
  EXPECT_GT(std::max(fw, fh), 0.85);  // the tighter axis is filled
  EXPECT_LE(std::max(fw, fh), 0.95);
  for (int k : {0, 599}) EXPECT_EQ(cv::countNonZero(r.mask.row(k)), 0);
  for (int k : {0, 799}) EXPECT_EQ(cv::countNonZero(r.mask.col(k)), 0);
  // A view clearly different from the one from above.
  const PreviewCamera top = preview_camera_from_above(m, 800, 600);
  EXPECT_LT(pc.T_world_cam.linear().col(2).dot(top.T_world_cam.linear().col(2)), std::cos(30.0 * M_PI / 180.0));
  EXPECT_THROW(frame_mesh_camera(m, R, 800, 600, 50.0, 0.5), Error);
  EXPECT_THROW(frame_mesh_camera(TexturedMesh{}, R, 800, 600), Error);
}

TEST(Preview, TrajectoryAndScaleBarAreDrawn) {
  const TexturedMesh m = floor_mesh(4.0, 2.0, 0.0, 0.0);
  const PreviewCamera pc = preview_camera_from_above(m, 400, 300);
  cv::Mat img(300, 400, CV_8UC3, cv::Scalar(0, 0, 0));
  // A path 1 m above the floor, and a point behind the camera that breaks it.
  std::vector<Eigen::Vector3d> path = {{-1, 0, 1}, {0, 0, 1}, {1, 0.5, 1}, {0, 0, 1e3}, {1.5, 0.5, 1}};
  EXPECT_EQ(draw_trajectory(&img, pc, path, {0, 0, 255}), 4);
  std::vector<cv::Mat> ch;
  cv::split(img, ch);
  EXPECT_GT(cv::countNonZero(ch[2]), 100);  // red line pixels
  // Scale bar: 1, 2 or 5 x 10^k, at most a fifth of the width.
  EXPECT_NEAR(scale_bar_length_m(0.01, 400), 0.5, 1e-12);  // 4 m across: 0.8 m -> 0.5 m
  EXPECT_NEAR(scale_bar_length_m(0.001, 1000), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(scale_bar_length_m(0.0, 400), 0.0);
  const double depth = (pc.T_world_cam.inverse() * Eigen::Vector3d(0, 0, 0)).z();
  const double bar = draw_caption(&img, pc, depth, "from above");
  EXPECT_GT(bar, 0.0);
  EXPECT_LE(bar / (depth / pc.camera.fx()), 0.2 * 400 + 1e-6);
}


TEST(WritePng, RoundTripsColourAndSixteenBitDepth) {
  const std::string dir = testing::make_temp_dir("render_png");
  cv::Mat color(10, 12, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat depth(10, 12, CV_16U, cv::Scalar(12345));
  write_png(dir + "/c.png", color);
  write_png(dir + "/sub/d.png", depth);
  const cv::Mat c = cv::imread(dir + "/c.png", cv::IMREAD_UNCHANGED);
  const cv::Mat d = cv::imread(dir + "/sub/d.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(c.type(), CV_8UC3);
  ASSERT_EQ(d.type(), CV_16U);
  EXPECT_EQ(cv::norm(c, color, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(d, depth, cv::NORM_INF), 0);
  EXPECT_THROW(write_png(dir + "/e.png", cv::Mat()), IoError);
  EXPECT_THROW(write_png(dir + "/f.png", cv::Mat(4, 4, CV_32F)), IoError);
}

// A vertical edge seen by a camera panning about its y axis: a rolling
// shutter slants it by fx * omega * line_s pixels per row.
TEST(RollingShutter, RendererSlantsAVerticalEdgeOfAPanningCamera) {
  const PinholeCamera cam(160, 120, 100, 100, 79.5, 59.5);
  TexturedMesh m;  // a wall at z = 2, x from -3 to 0 (its right edge on the optical axis)
  m.positions = {{-3, -3, 2}, {0, -3, 2}, {0, 3, 2}, {-3, 3, 2}};
  m.faces = {{0, 2, 1}, {0, 3, 2}};
  MeshRenderer r(m);
  RollingShutter rs;
  rs.line_s = 1e-3;
  rs.mid_row = 59.5;
  rs.omega_cam_rad_s = Eigen::Vector3d(0, 1.0, 0);  // panning right: a later row sees the wall further left
  const auto edge_col = [](const RenderResult& rr, int y) {
    int last = -1;
    for (int x = 0; x < rr.mask.cols; ++x)
      if (rr.mask.at<uint8_t>(y, x)) last = x;
    return last;
  };
  const RenderResult gs = r.render(cam, Pose::Identity());
  const RenderResult rsr = r.render(cam, Pose::Identity(), rs);
  EXPECT_EQ(edge_col(gs, 5), edge_col(gs, 114));
  // Rows 5 and 114: 109 rows * 1e-3 s/row * 1 rad/s = 0.109 rad apart, ~fx * 0.109 = 10.9 px.
  const double expected = 100 * 1.0 * 1e-3 * (114 - 5);
  EXPECT_NEAR(edge_col(rsr, 5) - edge_col(rsr, 114), expected, 1.5);
  EXPECT_NEAR(edge_col(rsr, 60), edge_col(gs, 60), 1.0);  // the middle row is the pose's
}

}  // namespace
}  // namespace seamesh

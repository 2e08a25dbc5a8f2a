// Rasteriser speed: a textured height field of ~100k triangles seen at
// 640x480 from an oblique viewpoint (the synthetic seabed's case) and from
// above, with texture, vertex colours and depth only.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "seamesh/render/rasterizer.h"

namespace {

seamesh::TexturedMesh height_field(int n) {
  seamesh::TexturedMesh m;
  const float step = 10.0f / (n - 1);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float x = -5 + step * i, y = -5 + step * j;
      m.positions.push_back({x, y, 0.2f * std::sin(1.3f * x) * std::cos(0.7f * y)});
      m.colors.push_back({(uint8_t)(i * 7), (uint8_t)(j * 3), 120});
    }
  cv::Mat page(2048, 2048, CV_8UC3);
  cv::randu(page, cv::Scalar::all(0), cv::Scalar::all(255));
  m.pages = {page};
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      auto uv = [&](int k) {
        return Eigen::Vector2f((float)(k % n) / (n - 1), (float)(k / n) / (n - 1));
      };
      m.faces.push_back({a, a + 1, a + n + 1});
      m.face_uvs.push_back({uv(a), uv(a + 1), uv(a + n + 1)});
      m.faces.push_back({a, a + n + 1, a + n});
      m.face_uvs.push_back({uv(a), uv(a + n + 1), uv(a + n)});
    }
  m.face_page.assign(m.faces.size(), 0);
  return m;
}

seamesh::Pose oblique_pose() {
  // 2.5 m above the field, looking forward-down 40 degrees below horizontal.
  const double pitch = 40.0 * M_PI / 180.0;
  Eigen::Matrix3d R;
  // Camera x = world x, camera z = forward (+y) tilted down, camera y = z x x.
  const Eigen::Vector3d z(0, std::cos(pitch), -std::sin(pitch)), x(1, 0, 0);
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  seamesh::Pose T = seamesh::Pose::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0, -3, 2.5);
  return T;
}

void run(benchmark::State& state, seamesh::RenderOptions::ColorSource src) {
  const seamesh::TexturedMesh mesh = height_field(224);  // 2 * 223^2 = 99,458 triangles
  seamesh::RenderOptions o;
  o.color_source = src;
  const seamesh::MeshRenderer r(mesh, o);
  const seamesh::PinholeCamera cam(640, 480, 525, 525, 319.5, 239.5);
  const seamesh::Pose T = oblique_pose();
  size_t covered = 0;
  for (auto _ : state) {
    const seamesh::RenderResult res = r.render(cam, T);
    covered = (size_t)cv::countNonZero(res.mask);
    benchmark::DoNotOptimize(res.depth_m.data);
  }
  state.counters["triangles"] = (double)mesh.faces.size();
  state.counters["covered_px"] = (double)covered;
}

void BM_RenderTextured(benchmark::State& s) { run(s, seamesh::RenderOptions::ColorSource::kTexture); }
void BM_RenderVertexColors(benchmark::State& s) { run(s, seamesh::RenderOptions::ColorSource::kVertexColors); }
void BM_RenderDepthOnly(benchmark::State& s) { run(s, seamesh::RenderOptions::ColorSource::kNone); }

void BM_RenderPreviewWholeMesh(benchmark::State& state) {
  const seamesh::TexturedMesh mesh = height_field(224);
  const seamesh::PreviewCamera pc = seamesh::choose_preview_camera(mesh, 640, 480);
  const seamesh::MeshRenderer r(mesh, seamesh::preview_render_options());
  for (auto _ : state) benchmark::DoNotOptimize(r.render(pc.camera, pc.T_world_cam).color.data);
}

}  // namespace

BENCHMARK(BM_RenderTextured)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_RenderVertexColors)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_RenderDepthOnly)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_RenderPreviewWholeMesh)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_MAIN();

#pragma once
// Offscreen software rasteriser for TexturedMesh: headless, no GPU, no GUI,
// so it runs in CI. Used by `seamesh eval map` (render the map at a real
// frame's pose and compare), by the synthetic sequence generator (exact
// ground-truth RGB-D) and for preview pictures.
//
// Conventions (as core/camera.h): camera frame x right, y down, z forward,
// metres; pixel (u, v) with the centre of the top-left pixel at (0, 0). A
// pixel is covered when its centre lies inside a projected triangle
// (top-left fill rule, so two triangles sharing an edge never both cover, nor
// both miss, a pixel on it). Projection is the ideal pinhole fx fy cx cy:
// the camera's distortion is ignored, so the output is an UNDISTORTED image.
//
// Method: vertices are transformed to the camera, triangles are clipped
// against the near plane (so a triangle partly behind the camera renders its
// visible part), rasterised over their bounding box with edge functions into
// a z-buffer of (depth, face, perspective-correct barycentrics), and then
// every covered pixel is shaded once (texture: bilinear, with per-face
// mip-map level selection; or vertex colours).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/mesh.h"
#include "seamesh/core/pose.h"
#include "seamesh/core/rolling_shutter.h"

namespace seamesh {

struct RenderOptions {
  // Colour of pixels no triangle covers, B G R.
  std::array<uint8_t, 3> background_bgr{0, 0, 0};
  // Clip distances along the optical axis, metres. Geometry nearer than
  // near_m is clipped away (not dropped whole); pixels beyond far_m are empty.
  double near_m = 0.01;
  double far_m = 1000.0;
  // Off by default: mapped meshes are seen from both sides in evaluation and
  // previews. When on, triangles whose projected winding is clockwise (normal
  // (v1-v0)x(v2-v0) facing away from the camera) are skipped.
  bool cull_backfaces = false;

  enum class ColorSource {
    kAuto,          // texture when mesh.has_texture(), else vertex colours
    kTexture,       // texture (falls back to vertex colours without one)
    kVertexColors,  // interpolated per-vertex colours (grey when absent)
    kNone           // geometry only: color is left empty (fastest)
  };
  ColorSource color_source = ColorSource::kAuto;
  // Bilinear texture filtering (off: nearest texel).
  bool bilinear = true;
  // Mip-mapped texture minification, level chosen per face from its
  // texel-to-pixel area ratio. Avoids aliasing when a large atlas is seen
  // from afar. Pyramids are built once per MeshRenderer.
  bool mipmaps = true;
  // The atlas pages are read at 1/texture_reduce of their size (1, 2, 4 or
  // 8): an overview of a large map needs neither the texels nor their memory.
  int texture_reduce = 1;
  // Headlight shading strength in [0, 1]: colour *= (1 - h) + h * |cos| of
  // the angle between the view ray and the face normal. 0 (default) keeps
  // the texture's photometry, which evaluation needs; previews use ~0.35 so
  // relief is visible.
  double headlight = 0.0;

  // Throws seamesh::Error naming the bad field.
  void check() const;
};

struct RenderResult {
  cv::Mat color;    // CV_8UC3 BGR; background where nothing (empty for ColorSource::kNone)
  cv::Mat depth_m;  // CV_32F, z along the optical axis in metres, NaN where nothing
  cv::Mat mask;     // CV_8U, 255 where covered, 0 elsewhere
  cv::Mat face_id;  // CV_32S, index into mesh.faces of the visible face, -1 none
  size_t triangles_drawn = 0;  // triangles (after clipping) that reached the rasteriser
};

// A mesh prepared for many renders (texture pyramids built once). render()
// is const and thread-safe: several threads may render different views of
// the same MeshRenderer at once. The renderer keeps its own shallow copy of
// the mesh (vertex arrays copied, texture pages shared), so the caller's mesh
// may go away.
class MeshRenderer {
 public:
  // Throws seamesh::Error when the mesh is inconsistent (a face index out of
  // range, face_uvs/face_page sizes wrong, a page index out of range, a page
  // that is not CV_8UC3) or the options fail check().
  explicit MeshRenderer(const TexturedMesh& mesh, const RenderOptions& options = {});
  ~MeshRenderer();
  MeshRenderer(MeshRenderer&&) noexcept;
  MeshRenderer& operator=(MeshRenderer&&) noexcept;

  // Renders the mesh seen by `camera` (ideal pinhole of its width x height,
  // distortion ignored) at T_world_cam (p_world = T_world_cam * p_cam).
  // Returns full-size images; an empty view gives background, NaN depth.
  RenderResult render(const PinholeCamera& camera, const Pose& T_world_cam) const;
  // The same seen by a rolling-shutter camera (rows of the pinhole image):
  // every vertex is placed where the row that sees it puts it, and the
  // triangles between are drawn linearly. Depth is along the row camera's
  // axis. An inactive `rolling_shutter` is the call above.
  RenderResult render(const PinholeCamera& camera, const Pose& T_world_cam, const RollingShutter& rolling_shutter) const;

  const RenderOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-shot convenience: MeshRenderer(mesh, options).render(camera, T_world_cam).
// For many views of one mesh build a MeshRenderer once instead.
RenderResult render_mesh(const TexturedMesh& mesh, const PinholeCamera& camera, const Pose& T_world_cam,
                         const RenderOptions& options = {});

// ---------------------------------------------------------------------------
// Preview pictures (report, README).

// Where a preview camera looks from, relative to the mesh. The "up" of a
// mesh is taken from its geometry, not from a world convention (SLAM maps
// use the first camera's frame, synthetic scenes z-up): the mesh's dominant
// surface normal, area-weighted, which points towards the cameras that made
// it (faces are counter-clockwise seen from their camera). The azimuth is
// measured about that axis from the mesh's longest horizontal extent.
struct PreviewView {
  double azimuth_deg = 30.0;    // around the up axis
  double elevation_deg = 45.0;  // above the dominant surface plane; 90 = straight down onto it
  double hfov_deg = 50.0;       // horizontal field of view of the preview camera
  double margin = 1.1;          // the bounding sphere scaled by this fits the view
};

struct PreviewCamera {
  PinholeCamera camera;  // width x height, no distortion
  Pose T_world_cam;
};

// Chooses a camera looking at the centre of the mesh's bounding box from the
// oblique viewpoint `view`, far enough for the whole mesh to fit. Throws
// seamesh::Error on an empty mesh or width/height <= 0.
PreviewCamera choose_preview_camera(const TexturedMesh& mesh, int width, int height, const PreviewView& view = {});

// A camera of orientation R_world_cam (orthonormalised) placed as near the
// mesh as it can be with every finite vertex in view and the mesh spanning
// 1/margin of the image along its tighter axis, centred (closed form: see
// preview.cc). Stray vertices, outside the 1st..99th percentile box along the
// camera's axes widened by a tenth of it, are not framed (and may fall outside). Throws seamesh::Error on an empty mesh, width/height <= 0,
// hfov_deg outside (1, 170) or margin < 1.
PreviewCamera frame_mesh_camera(const TexturedMesh& mesh, const Eigen::Matrix3d& R_world_cam, int width, int height,
                                double hfov_deg = 50.0, double margin = 1.1);

// frame_mesh_camera() looking straight down the mesh's up axis (PreviewView),
// image right along its longest horizontal extent. Same failures.
PreviewCamera preview_camera_from_above(const TexturedMesh& mesh, int width, int height, double hfov_deg = 50.0,
                                        double margin = 1.1);

// Centre of the bounding box of the mesh's finite vertices. Throws on an empty mesh.
Eigen::Vector3d mesh_center(const TexturedMesh& mesh);

// Draws the camera centres (world frame, metres) as a polyline projected
// into `bgr` (CV_8UC3) from pc, with a ring at the first visible one; a centre
// behind the preview camera breaks the line. Drawn over the mesh (no
// occlusion). Returns the number of centres projected.
int draw_trajectory(cv::Mat* bgr, const PreviewCamera& pc, const std::vector<Eigen::Vector3d>& centres_world,
                    const std::array<uint8_t, 3>& color_bgr);

// Length of a scale bar, metres: the largest 1, 2 or 5 x 10^k that is at
// most a fifth of width_px at metres_per_pixel. 0 for a non-positive scale.
double scale_bar_length_m(double metres_per_pixel, int width_px);

// Draws a darkened strip along the bottom of `bgr` (CV_8UC3) with a scale
// bar, true at depth_m in front of pc (metres), and `caption`. Returns the
// bar's length in metres (0: none drawn).
double draw_caption(cv::Mat* bgr, const PreviewCamera& pc, double depth_m, const std::string& caption);

// Render options for previews: dark blue-grey background, headlight 0.35.
RenderOptions preview_render_options();

// Renders the mesh from choose_preview_camera(). Same failures.
RenderResult render_preview(const TexturedMesh& mesh, int width, int height, const PreviewView& view = {},
                            const RenderOptions& options = preview_render_options());

// Writes an image as PNG (CV_8UC1/3/4 or CV_16UC1), atomically (temporary
// file then rename). Throws IoError naming the path when the image is empty,
// of an unsupported type, or cannot be written.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace seamesh

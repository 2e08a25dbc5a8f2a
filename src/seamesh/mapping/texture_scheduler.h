#pragma once
// Texture scheduling for the mesh mapper (mesh_mapper.h): which views of
// each face are kept, the image store that holds their frames, and when the
// views are baked into the face's atlas patch.
//
// A face's texture comes from its best-scored views (frontal, close, sharp:
// MappingOptions::texture_views of them) while it is in the window. Each is
// blended into the face's patch (a running weighted mean laid out on its
// best view) when its frame's image leaves the store, a bounded number of
// texels per frame (MappingOptions::bake_texels_per_frame), so no frame
// pays for a burst of copies. A patch starts again only for a clearly better
// view (kRebakeGain higher score with one view, higher resolution with
// several, higher score again for a face back from a revisit). The store
// holds the last window_frames frames' images, and a few leaving ones.
//
// Final pages leave memory: a page the packer has moved past, not written
// for longer than the store's life and with no pending view on it, is
// encoded once (MappingOptions::atlas_format) and released, into a file of
// set_spill_dir()'s folder when set. A face on such a page takes no more
// views into its patch; a clearly better view (the rule above) still
// restarts it on a page in memory. So the pages in memory are bounded by
// what the recent frames texture, not by the map. The texels no live patch
// uses are filled from the patches around them (fill_gutters,
// MappingOptions::atlas_fill_gutters) when a page is encoded and in the
// pages texture_mesh() gives.
#include <Eigen/Core>
#include <array>
#include <deque>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/mesh.h"
#include "seamesh/mapping/mapping_options.h"
#include "seamesh/mapping/texture_atlas.h"

namespace seamesh {

enum class TextureSource { kEnhanced, kRaw };

// A view of a face: a texture source.
struct TexView {
  int seq = -1;              // the frame's sequence number
  double score = -1.0;       // |cos| * fx / depth * sharpness^w; <= 0: not a view
  double resolution = -1.0;  // |cos| * fx / depth: texels per metre the view can give
  std::array<Eigen::Vector2d, 3> px;  // the vertices' undistorted pixels in it
};

class TextureScheduler {
 public:
  // A score (one view) or resolution (several) this much higher restarts a patch.
  static constexpr double kRebakeGain = 1.25;
  // At most this many leaving frames wait for their patches; beyond, the
  // oldest is baked at once (bounds the store at window_frames + this).
  static constexpr int kMaxLeaving = 4;

  TextureScheduler(const PinholeCamera& camera, const MappingOptions& options);

  // A new face; faces are numbered 0, 1, ... in the order they are added.
  void add_face();
  size_t num_faces() const { return faces_.size(); }
  // Face `id` is back in the window after it had left (true), or has left
  // it (false): while true, a clearly better score restarts its patch,
  // whatever texture_views is.
  void set_revisit_rebake(int id, bool on);
  // Face `id`'s vertices moved (a revisit corrected them): its next view
  // restarts its patch, whatever its score, so the texture follows the
  // geometry; the old patch stays until then.
  void restart_at_next_view(int id) { faces_[static_cast<size_t>(id)].restart = true; }

  // Face `id` left the map (a duplicate surface merged away): its pending
  // views are dropped, so no bake, page or stored frame waits on it, and
  // it takes no more views. Its patch, if any, stays where it is (atlas
  // space is not reclaimed); texture_mesh() still gives it a uv.
  void remove_face(int id);
  bool removed(int id) const { return faces_[static_cast<size_t>(id)].removed; }
  // The score of face `id`'s texture: its patch's reference view, else its
  // best pending view; 0 for an untextured face.
  double texture_score(int id) const;

  // Starts frame `seq` (increasing by one per frame): the views recorded
  // until end_frame() are of it. gain_*: the colour scale that brings its
  // images to the map's exposure (1: none).
  void begin_frame(int seq, double gain_enhanced, double gain_raw);
  // The current frame sees face `id` whole: a texture view, kept if it is
  // among the best-scored the face can still take.
  void record_view(int id, const TexView& v);
  // Ends the current frame: keeps its images (BGR8, the sources in use;
  // `raw` may be `enhanced`) while it may be a best view, and bakes the
  // views of the frames that leave the window, within the frame's budget.
  void end_frame(const cv::Mat& enhanced, const cv::Mat& raw);

  // Fills m's face_uvs, face_page and pages from `source`; m holds the
  // faces in id order. Faces with pending views are baked on copies of the
  // pages, so the scheduler can go on.
  void texture_mesh(TextureSource source, TexturedMesh* m) const;

  // Frames whose images are stored (the window, the current one excluded,
  // and those leaving it).
  size_t stored_frames() const { return store_.size(); }
  // Where final pages are written (atlas_<source>_<page>.jpg|png); empty
  // (default): they are kept encoded in memory. The folder must exist and
  // outlive the meshes texture_mesh() gives (they refer to its files).
  void set_spill_dir(const std::string& dir) { spill_dir_ = dir; }
  // Atlas pages made, and how many of them are final and encoded.
  size_t num_pages() const { return static_cast<size_t>(packer_.num_pages()); }
  size_t final_pages() const;
  // Whether face `id` has views not blended into its patch yet, and how
  // many views its patch holds.
  bool pending(int id) const { return faces_[static_cast<size_t>(id)].pending(); }
  int blended(int id) const { return faces_[static_cast<size_t>(id)].blended; }

 private:
  struct FaceTexture {
    // Back in the window after it had left (set_revisit_rebake).
    bool revisit_rebake = false;
    bool restart = false;  // restart_at_next_view()
    bool removed = false;  // remove_face()
    // Views not blended into the patch yet, best score first: at most
    // MappingOptions::texture_views - blended. Their images are all in the
    // store: each is blended in when its image leaves it.
    std::vector<TexView> views;
    bool pending() const { return !views.empty(); }
    // The patch in the atlas: laid out on the reference view `ref` (the best
    // view of its first bake), at `slot`; `blended` views of total weight
    // `blend_w` are averaged into it (0: no patch yet).
    TexView ref;
    int blended = 0;
    double blend_w = 0.0;
    PatchRect rect;
    AtlasPacker::Slot slot;
    std::array<Eigen::Vector2f, 3> uv;
  };

  // A recent frame's images, kept for texturing while they may be a best view.
  struct StoredFrame {
    int seq = -1;
    cv::Mat enhanced, raw;  // only the sources in use
    // Colour scale that brings each image to the map's exposure
    // (MappingOptions::exposure_compensation; 1 when off).
    double gain_enhanced = 1.0, gain_raw = 1.0;
    std::vector<int> viewers;  // faces that took this frame as a view (stale entries are skipped)
    // Once out of the window the frame is "leaving": the faces it still owes
    // a view (`bake`, in start_leaving's order) get it, a budget of texels per
    // frame, and it leaves the store when they are all done.
    bool leaving = false;
    std::vector<int> bake;
    size_t next_bake = 0;
  };

  // What a bake did to one face: its reference view, patch and slot (new
  // ones when it had no patch), and the views and weight it blended in.
  struct Baked {
    TexView ref;
    PatchRect rect;
    AtlasPacker::Slot slot;
    int views = 0;
    double weight = 0;
  };

  const StoredFrame& frame_of(int seq) const;
  static void clear_rows(const cv::Mat& page, int& cleared, int rows_needed);
  void clear_all_pages() const;
  double bake_cost(const FaceTexture& f, int only_seq) const;
  template <class Done>
  void texture_faces(const std::vector<int>& ids, AtlasPacker& pk, std::vector<cv::Mat>* pe, std::vector<cv::Mat>* pr,
                     const Done& done, std::vector<bool>* cloned, int only_seq = -1,
                     std::vector<int>* cleared_e = nullptr, std::vector<int>* cleared_r = nullptr) const;
  std::array<Eigen::Vector2f, 3> patch_uvs(const Baked& b) const;
  void start_leaving(StoredFrame& sf);
  void bake_leaving(double budget, bool one_frame = false);
  bool page_is_final(int page) const {
    return page >= 0 && page < static_cast<int>(page_state_.size()) && page_state_[static_cast<size_t>(page)].final();
  }
  void release_final_pages();
  // Fills the gutters of a final page around its live patches, encodes it
  // and writes it out (set_spill_dir) or keeps it in memory.
  EncodedPage encode_final(cv::Mat& page, int& cleared, const std::vector<cv::Rect>& patches, const char* source,
                           int index) const;
  // Where a patch lies on its page.
  static cv::Rect patch_box(const AtlasPacker::Slot& slot, const PatchRect& rect);

  PinholeCamera camera_;
  MappingOptions opt_;
  std::vector<FaceTexture> faces_;
  std::deque<StoredFrame> store_;  // the last N frames' images
  StoredFrame current_;            // the frame between begin_frame and end_frame
  AtlasPacker packer_;
  std::vector<cv::Mat> pages_enhanced_, pages_raw_;
  // Rows of each page cleared so far. A new page is not cleared at once
  // (that, with the page faults of first touch, stalls one frame): the shelf
  // packer fills a page top-down, so rows are cleared just ahead of the
  // patches written into them; texture_mesh clears the rest.
  mutable std::vector<int> cleared_enhanced_, cleared_raw_;
  // Final pages (see the header): per page, the last frame that baked into
  // it, the faces packed on it, and its encoded files once it is final.
  struct PageState {
    int last_write = -1;
    std::vector<int> faces;
    EncodedPage enhanced, raw;
    bool final() const { return !enhanced.empty() || !raw.empty(); }
  };
  int seq_ = -1;
  std::string spill_dir_;
  std::vector<PageState> page_state_;
};

}  // namespace seamesh

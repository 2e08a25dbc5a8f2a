#include "seamesh/mapping/texture_scheduler.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include <filesystem>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"

namespace seamesh {

TextureScheduler::TextureScheduler(const PinholeCamera& camera, const MappingOptions& options)
    : camera_(camera), opt_(options), packer_(options.atlas_page_px) {}

void TextureScheduler::add_face() { faces_.emplace_back(); }

void TextureScheduler::set_revisit_rebake(int id, bool on) { faces_[static_cast<size_t>(id)].revisit_rebake = on; }

void TextureScheduler::remove_face(int id) {
  FaceTexture& f = faces_[static_cast<size_t>(id)];
  f.removed = true;
  f.revisit_rebake = false;
  f.restart = false;
  std::vector<TexView>().swap(f.views);
}

double TextureScheduler::texture_score(int id) const {
  const FaceTexture& f = faces_[static_cast<size_t>(id)];
  if (f.blended > 0) return std::max(0.0, f.ref.score);
  return f.views.empty() ? 0.0 : std::max(0.0, f.views.front().score);
}

void TextureScheduler::begin_frame(int seq, double gain_enhanced, double gain_raw) {
  seq_ = seq;
  current_ = StoredFrame();
  current_.seq = seq;
  current_.gain_enhanced = gain_enhanced;
  current_.gain_raw = gain_raw;
}

void TextureScheduler::end_frame(const cv::Mat& enhanced, const cv::Mat& raw) {
  StoredFrame sf = std::move(current_);
  current_ = StoredFrame();
  if (opt_.texture_enhanced()) sf.enhanced = enhanced.clone();
  if (opt_.texture_raw()) sf.raw = raw.clone();
  store_.push_back(std::move(sf));
  int leaving = 0;
  for (size_t k = 0; k < store_.size(); ++k) {
    if (static_cast<int>(store_.size() - k) <= opt_.window_frames) break;
    if (!store_[k].leaving) start_leaving(store_[k]);
    ++leaving;
  }
  // Too many frames waiting: the oldest ones are baked whole.
  for (; leaving > kMaxLeaving; --leaving) bake_leaving(std::numeric_limits<double>::infinity(), true);
  bake_leaving(opt_.bake_texels_per_frame > 0 ? opt_.bake_texels_per_frame : std::numeric_limits<double>::infinity());
  release_final_pages();
}

size_t TextureScheduler::final_pages() const {
  return static_cast<size_t>(
      std::count_if(page_state_.begin(), page_state_.end(), [](const PageState& p) { return p.final(); }));
}

EncodedPage TextureScheduler::encode_final(cv::Mat& page, int& cleared, const std::vector<cv::Rect>& patches,
                                           const char* source, int index) const {
  clear_rows(page, cleared, page.rows);
  if (opt_.atlas_fill_gutters) fill_gutters(page, patches);
  const AtlasEncoding enc = opt_.atlas_encoding();
  std::vector<uchar> bytes = encode_page(page, enc);
  EncodedPage e;
  if (spill_dir_.empty()) {
    e.bytes = std::make_shared<const std::vector<uchar>>(std::move(bytes));
    return e;
  }
  e.path = (std::filesystem::path(spill_dir_) / fmt::format("atlas_{}_{}{}", source, index, enc.extension())).string();
  write_file_atomic(e.path, std::string(bytes.begin(), bytes.end()));
  return e;
}

// A page is final once the packer has moved past it, nothing has been baked
// into it for longer than a frame stays in the store (so its faces' views
// have come in), and none of its faces has a view pending. It is encoded
// and released; record_view() then lets no view into its patches.
void TextureScheduler::release_final_pages() {
  const int current = packer_.num_pages() - 1;
  const int quiet = opt_.window_frames + kMaxLeaving + 1;
  for (int p = 0; p < current && p < static_cast<int>(page_state_.size()); ++p) {
    PageState& st = page_state_[static_cast<size_t>(p)];
    if (st.final() || seq_ - st.last_write <= quiet) continue;
    const bool busy = std::any_of(st.faces.begin(), st.faces.end(), [&](int id) {
      const FaceTexture& f = faces_[static_cast<size_t>(id)];
      return f.slot.page == p && f.blended > 0 && f.pending();
    });
    if (busy) {
      st.last_write = seq_;  // look again later
      continue;
    }
    std::vector<cv::Rect> live;
    for (int id : st.faces) {
      const FaceTexture& f = faces_[static_cast<size_t>(id)];
      if (f.slot.page == p && f.blended > 0) live.push_back(patch_box(f.slot, f.rect));
    }
    if (opt_.texture_enhanced()) {
      st.enhanced = encode_final(pages_enhanced_[p], cleared_enhanced_[p], live, "enhanced", p);
      pages_enhanced_[p] = cv::Mat();
    }
    if (opt_.texture_raw()) {
      st.raw = encode_final(pages_raw_[p], cleared_raw_[p], live, "raw", p);
      pages_raw_[p] = cv::Mat();
    }
    std::vector<int>().swap(st.faces);
  }
}

// A baked patch starts again from scratch (a new reference, re-packed) only
// for a clearly better view, which bounds the atlas space spent on
// re-texturing: with one view a sharper or closer one (the texture is that
// view), with several a view of clearly higher resolution (the blend
// already averages out blur). A face whose vertices moved
// (restart_at_next_view) restarts at its next view.
void TextureScheduler::record_view(int id, const TexView& v) {
  FaceTexture& f = faces_[static_cast<size_t>(id)];
  if (f.removed) return;
  if (f.blended > 0) {
    const bool better = opt_.texture_views == 1 || f.revisit_rebake ? v.score > kRebakeGain * f.ref.score
                                                                   : v.resolution > kRebakeGain * f.ref.resolution;
    if (better || (f.restart && v.score > 0)) {
      f.blended = 0;
      f.blend_w = 0;
      f.revisit_rebake = false;
    }
  }
  if (v.score > 0) f.restart = false;
  // A patch on a final page is not written again (only restarted, above).
  const int room = f.blended > 0 && page_is_final(f.slot.page) ? 0 : opt_.texture_views - f.blended;
  if (room <= 0 || !(v.score > 0)) return;
  const auto it = std::find_if(f.views.begin(), f.views.end(), [&](const TexView& o) { return o.score < v.score; });
  if (it - f.views.begin() >= room) return;
  f.views.insert(it, v);
  if (static_cast<int>(f.views.size()) > room) f.views.pop_back();
  current_.viewers.push_back(id);
}

const TextureScheduler::StoredFrame& TextureScheduler::frame_of(int seq) const {
  SEAMESH_CHECK(!store_.empty(), "no stored frame");
  const int k = seq - store_.front().seq;
  SEAMESH_CHECK(k >= 0 && k < static_cast<int>(store_.size()), "best view left the image store_");
  return store_[static_cast<size_t>(k)];
}

// Clears rows [cleared, rows_needed) of a lazily cleared page.
void TextureScheduler::clear_rows(const cv::Mat& page, int& cleared, int rows_needed) {
  rows_needed = std::min(rows_needed, page.rows);
  if (rows_needed <= cleared) return;
  cv::Mat rows = page.rowRange(cleared, rows_needed);
  rows.setTo(cv::Scalar::all(0));
  cleared = rows_needed;
}

// Clears what is left of every page (before the pages are handed out).
void TextureScheduler::clear_all_pages() const {
  for (auto [pages, cleared] : {std::pair{&pages_enhanced_, &cleared_enhanced_}, std::pair{&pages_raw_, &cleared_raw_}})
    for (size_t i = 0; i < pages->size(); ++i) clear_rows((*pages)[i], (*cleared)[i], (*pages)[i].rows);
}

// Texels a face's bake costs: its patch box (an upper bound of the
// texels blended) times the views blended into it.
double TextureScheduler::bake_cost(const FaceTexture& f, int only_seq) const {
  const PatchRect r = f.blended > 0 ? f.rect : patch_rect(f.views.front().px, opt_.texel_density, opt_.texture_margin_px);
  return static_cast<double>(r.w) * r.h * (only_seq >= 0 ? 1.0 : static_cast<double>(f.views.size()));
}

// Blends the pending views of faces `ids` (all of them, or only the view
// of frame only_seq) into their patches in `pe`/`pr` (enhanced / raw
// pages, null: not made); a face without a patch
// gets one packed by `pk`, laid out on its best pending view (new patches
// are packed tallest first, what the shelf packer wants). Reports each
// face through done(id, Baked). `cloned`: build_mesh works on shallow
// copies, so a page is deep-copied before its first write. `cleared` (one
// per page set, or null) is the lazily cleared row count of the mapper's
// own pages; without it new pages are allocated cleared.
template <class Done>
void TextureScheduler::texture_faces(const std::vector<int>& ids, AtlasPacker& pk, std::vector<cv::Mat>* pe, std::vector<cv::Mat>* pr,
                                     const Done& done, std::vector<bool>* cloned, int only_seq,
                                     std::vector<int>* cleared_e, std::vector<int>* cleared_r) const {
  struct Job {
    int id;
    Baked b;
  };
  std::vector<Job> jobs;
  jobs.reserve(ids.size());
  for (int id : ids) {
    const FaceTexture& f = faces_[id];
    if (!f.pending()) continue;
    Job j{id, {}};
    j.b.ref = f.blended > 0 ? f.ref : f.views.front();
    j.b.rect = f.blended > 0 ? f.rect : patch_rect(j.b.ref.px, opt_.texel_density, opt_.texture_margin_px);
    jobs.push_back(j);
  }
  std::stable_sort(jobs.begin(), jobs.end(), [&](const Job& a, const Job& b) {
    const bool na = faces_[a.id].blended == 0, nb = faces_[b.id].blended == 0;
    return na != nb ? na : (na && a.b.rect.h > b.b.rect.h);
  });
  const int P = pk.page_px();
  std::vector<PatchView> views;
  for (Job& j : jobs) {
    const FaceTexture& f = faces_[j.id];
    const bool fresh = f.blended == 0;
    j.b.slot = fresh ? pk.allocate(j.b.rect.w, j.b.rect.h) : f.slot;
    const AtlasPacker::Slot& slot = j.b.slot;
    for (auto [pages, source, gain, cleared] :
         {std::tuple{pe, &StoredFrame::enhanced, &StoredFrame::gain_enhanced, cleared_e},
          std::tuple{pr, &StoredFrame::raw, &StoredFrame::gain_raw, cleared_r}}) {
      if (!pages) continue;
      while (static_cast<int>(pages->size()) <= slot.page) {
        if (cleared) {
          pages->push_back(cv::Mat(P, P, CV_8UC3));
          cleared->push_back(0);
        } else {
          pages->push_back(cv::Mat(P, P, CV_8UC3, cv::Scalar::all(0)));
        }
      }
      SEAMESH_CHECK(!(*pages)[slot.page].empty(), "a bake into a final atlas page");
      // Include the packer's 1-texel gap below the patch.
      if (cleared) clear_rows((*pages)[slot.page], (*cleared)[slot.page], slot.y + j.b.rect.h + 1);
      if (cloned) {
        if (cloned->size() < pages->size()) cloned->resize(pages->size(), false);
        if (!(*cloned)[slot.page]) {
          (*pages)[slot.page] = (*pages)[slot.page].clone();
          (*cloned)[slot.page] = true;
        }
      }
      views.clear();
      j.b.weight = 0;
      for (const TexView& v : f.views) {
        if (only_seq >= 0 && v.seq != only_seq) continue;
        const double w = std::pow(v.score, opt_.texture_blend_power);
        const StoredFrame& vf = frame_of(v.seq);
        views.push_back({&(vf.*source), v.px, w, vf.*gain});
        j.b.weight += w;
      }
      blend_patch(views, j.b.ref.px, fresh ? 0.0 : f.blend_w, opt_.texture_margin_px, camera_, j.b.rect,
                  opt_.texel_density, (*pages)[slot.page](cv::Rect(slot.x, slot.y, j.b.rect.w, j.b.rect.h)));
    }
    j.b.views = only_seq >= 0 ? 1 : static_cast<int>(f.views.size());
    done(j.id, j.b);
  }
}

cv::Rect TextureScheduler::patch_box(const AtlasPacker::Slot& slot, const PatchRect& rect) {
  return {slot.x, slot.y, rect.w, rect.h};
}

// The UVs of a patch's vertices.
std::array<Eigen::Vector2f, 3> TextureScheduler::patch_uvs(const Baked& b) const {
  std::array<Eigen::Vector2f, 3> uv;
  for (int k = 0; k < 3; ++k) uv[k] = patch_uv(b.slot, b.rect, opt_.texel_density, packer_.page_px(), b.ref.px[k]);
  return uv;
}

// A stored frame leaves the window: list the faces it still owes a bake
// (those with a pending view of it). Faces without a patch come first,
// the tallest first (what the shelf packer wants); faces with one follow
// in the order they lie in this frame's image, so the reads from it run
// through memory in order.
void TextureScheduler::start_leaving(StoredFrame& sf) {
  sf.leaving = true;
  struct Entry {
    bool fresh;
    double key;  // patch height, or the view's top row
    int id;
  };
  std::vector<Entry> e;
  for (int id : sf.viewers) {
    const FaceTexture& f = faces_[id];
    const auto v = std::find_if(f.views.begin(), f.views.end(), [&](const TexView& v) { return v.seq == sf.seq; });
    if (v == f.views.end()) continue;
    if (f.blended == 0)
      e.push_back(
          {true, static_cast<double>(patch_rect(f.views.front().px, opt_.texel_density, opt_.texture_margin_px).h), id});
    else
      e.push_back({false, std::min({v->px[0].y(), v->px[1].y(), v->px[2].y()}), id});
  }
  std::stable_sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) {
    return a.fresh != b.fresh ? a.fresh : (a.fresh ? a.key > b.key : a.key < b.key);
  });
  sf.bake.clear();
  for (const Entry& x : e) sf.bake.push_back(x.id);
  sf.next_bake = 0;
}

// Blends the views of leaving frames into their faces' patches, oldest
// first, until `budget` texels are spent (the last face may overrun it); a
// frame whose faces are all done leaves the store. Spreading the work over
// frames keeps the per-frame time flat: the first frames of a sequence
// own many patches each.
// With one_frame, stops after the first frame has left.
void TextureScheduler::bake_leaving(double budget, bool one_frame) {
  while (!store_.empty() && store_.front().leaving) {
    StoredFrame& sf = store_.front();
    std::vector<int> chunk;
    while (sf.next_bake < sf.bake.size() && budget > 0) {
      const int id = sf.bake[sf.next_bake++];
      const FaceTexture& f = faces_[id];
      // The view may have been dropped for better ones since.
      if (!std::any_of(f.views.begin(), f.views.end(), [&](const TexView& v) { return v.seq == sf.seq; })) continue;
      if (std::find(chunk.begin(), chunk.end(), id) != chunk.end()) continue;
      budget -= bake_cost(f, sf.seq);
      chunk.push_back(id);
    }
    texture_faces(chunk, packer_, opt_.texture_enhanced() ? &pages_enhanced_ : nullptr,
                  opt_.texture_raw() ? &pages_raw_ : nullptr,
                  [this, seq = sf.seq](int id, const Baked& b) {
                    FaceTexture& f = faces_[id];
                    const size_t page = static_cast<size_t>(b.slot.page);
                    if (page_state_.size() <= page) page_state_.resize(page + 1, PageState{seq_, {}, {}, {}});
                    page_state_[page].last_write = seq_;
                    if (f.blended == 0) {
                      f.ref = b.ref;
                      f.rect = b.rect;
                      f.slot = b.slot;
                      f.uv = patch_uvs(b);
                      page_state_[page].faces.push_back(id);
                    }
                    f.blended += b.views;
                    f.blend_w += b.weight;
                    f.views.erase(std::remove_if(f.views.begin(), f.views.end(),
                                                 [seq](const TexView& v) { return v.seq == seq; }),
                                  f.views.end());
                    if (f.views.empty()) f.views.shrink_to_fit();
                  },
                  nullptr, sf.seq, &cleared_enhanced_, &cleared_raw_);
    if (sf.next_bake < sf.bake.size()) return;  // budget spent
    store_.pop_front();
    if (one_frame) return;
  }
}

void TextureScheduler::texture_mesh(TextureSource source, TexturedMesh* m) const {
  m->face_uvs.resize(faces_.size());
  m->face_page.resize(faces_.size());
  std::vector<int> pending;
  for (size_t i = 0; i < faces_.size(); ++i) {
    m->face_uvs[i] = faces_[i].uv;
    m->face_page[i] = faces_[i].slot.page;
    if (faces_[i].pending()) pending.push_back(static_cast<int>(i));
  }
  clear_all_pages();
  std::vector<cv::Mat> pages = source == TextureSource::kEnhanced ? pages_enhanced_ : pages_raw_;  // shallow
  AtlasPacker pk = packer_;
  std::vector<bool> cloned;
  // The patches the mesh uses, per page (the others are dead: their faces
  // were re-textured elsewhere).
  std::vector<std::vector<cv::Rect>> live(static_cast<size_t>(pk.num_pages()));
  auto add_live = [&live](const AtlasPacker::Slot& slot, const PatchRect& rect) {
    if (slot.page < 0) return;
    if (live.size() <= static_cast<size_t>(slot.page)) live.resize(static_cast<size_t>(slot.page) + 1);
    live[static_cast<size_t>(slot.page)].push_back(patch_box(slot, rect));
  };
  for (const FaceTexture& f : faces_)
    if (f.blended > 0) add_live(f.slot, f.rect);
  texture_faces(pending, pk, source == TextureSource::kEnhanced ? &pages : nullptr,
                source == TextureSource::kRaw ? &pages : nullptr,
                [&](int id, const Baked& b) {
                  m->face_uvs[id] = faces_[id].blended > 0 ? faces_[id].uv : patch_uvs(b);
                  m->face_page[id] = b.slot.page;
                  if (faces_[id].blended == 0) add_live(b.slot, b.rect);
                },
                &cloned);
  // Gutters filled on the pages still in memory (final ones were filled
  // when they were encoded), on copies.
  cloned.resize(pages.size(), false);
  for (size_t p = 0; p < pages.size() && opt_.atlas_fill_gutters; ++p) {
    if (pages[p].empty() || p >= live.size()) continue;
    if (!cloned[p]) pages[p] = pages[p].clone();
    fill_gutters(pages[p], live[p]);
  }
  m->pages = std::move(pages);
  m->encoded_pages.assign(m->pages.size(), EncodedPage{});
  for (size_t p = 0; p < page_state_.size() && p < m->pages.size(); ++p)
    m->encoded_pages[p] = source == TextureSource::kEnhanced ? page_state_[p].enhanced : page_state_[p].raw;
  m->atlas_encoding = opt_.atlas_encoding();
}

}  // namespace seamesh

#include "seamesh/tracking/relocalisation.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

#include "seamesh/tracking/matcher.h"
#include "seamesh/tracking/optimizer.h"

namespace seamesh::tracking {

int drop_outliers(Frame& cur) {
  int n = 0;
  for (size_t i = 0; i < cur.size(); ++i) {
    if (!cur.points[i]) continue;
    if (cur.outlier[i]) {
      cur.points[i] = nullptr;
      cur.outlier[i] = 0;
    } else if (cur.points[i]->in_map && !cur.points[i]->observations.empty()) {
      ++n;
    }
  }
  return n;
}

int localise_against(Frame& cur, const KeyFrame& kf, const cv::Mat& K, const LocaliseOptions& o) {
  std::fill(cur.points.begin(), cur.points.end(), nullptr);
  std::fill(cur.outlier.begin(), cur.outlier.end(), 0);
  if (search_keyframe(kf, cur) < o.min_matches) return 0;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  std::vector<int> which;
  for (size_t i = 0; i < cur.size(); ++i)
    if (cur.points[i]) {
      const auto& p = cur.points[i]->p_world;
      obj.emplace_back(p.x(), p.y(), p.z());
      img.emplace_back(cur.features.px[i].x(), cur.features.px[i].y());
      which.push_back(static_cast<int>(i));
    }
  cv::Mat rvec, tvec;
  std::vector<int> inl;
  cv::setRNGSeed(o.seed);
  if (!cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, o.ransac_iterations, o.ransac_px,
                          o.ransac_confidence, inl, cv::SOLVEPNP_EPNP) ||
      static_cast<int>(inl.size()) < o.min_ransac_inliers) {
    std::fill(cur.points.begin(), cur.points.end(), nullptr);
    return 0;
  }
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(Rcv, R);
  cv::cv2eigen(tvec, t);
  cur.T_cam_world = Pose::Identity();
  cur.T_cam_world.linear() = R;
  cur.T_cam_world.translation() = t;
  std::vector<char> is_in(cur.size(), 0);
  for (int k : inl) is_in[which[k]] = 1;
  for (int i : which)
    if (!is_in[i]) cur.points[i] = nullptr;
  int good = optimize_pose(cur);
  drop_outliers(cur);
  if (good < o.min_optimised_inliers) {
    std::fill(cur.points.begin(), cur.points.end(), nullptr);
    return good;
  }
  if (good < o.target_inliers || o.always_extend) {
    std::vector<MapPointPtr> pts;
    std::set<MapPoint*> uniq;
    for (auto& mp : cur.points)
      if (mp) uniq.insert(mp.get());
    std::vector<KeyFrame*> around = kf.best_covisibles(o.covisibles);
    around.push_back(const_cast<KeyFrame*>(&kf));
    for (KeyFrame* a : around)
      for (const auto& mp : a->points)
        if (mp && !mp->bad && uniq.insert(mp.get()).second) pts.push_back(mp);
    for (auto& mp : cur.points)
      if (mp) mp->last_seen_frame = cur.id;
    search_local_points(cur, pts, o.search_th, o.count_visible);
    good = optimize_pose(cur);
    drop_outliers(cur);
  }
  return good;
}

Frame frame_of_keyframe(const KeyFrame& kf) {
  Frame f;
  f.id = kf.frame_id;
  f.stamp_s = kf.stamp_s;
  f.features = kf.features;
  f.grid = kf.grid;
  f.points.assign(kf.features.size(), nullptr);
  f.outlier.assign(kf.features.size(), 0);
  f.T_cam_world = kf.T_cam_world();
  f.has_pose = true;
  f.cam = kf.cam;
  return f;
}

}  // namespace seamesh::tracking

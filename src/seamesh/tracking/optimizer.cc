// The one file of seamesh_tracking that includes Ceres.
#include "seamesh/tracking/optimizer.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <unordered_map>

#include "seamesh/core/timer.h"

namespace seamesh::tracking {

namespace {
// The (stereo) reprojection residual of a point P in the camera frame,
// scaled by inv_sigma (r[2] = 0 unless dim == 3), and d(u, v, u_right)/dP,
// scaled the same way, when Jp is given. False when P is not in front.
bool stereo_residual(const ProjectionModel& m, const Eigen::Vector3d& P, const Eigen::Vector3d& obs, double inv_sigma,
                     int dim, double* r, Eigen::Matrix3d* Jp) {
  if (P.z() <= 1e-6) return false;
  const double iz = 1.0 / P.z(), iz2 = iz * iz;
  const double u = m.fx * P.x() * iz + m.cx;
  const double v = m.fy * P.y() * iz + m.cy;
  r[0] = (u - obs.x()) * inv_sigma;
  r[1] = (v - obs.y()) * inv_sigma;
  r[2] = dim == 3 ? (u - m.bf * iz - obs.z()) * inv_sigma : 0.0;
  if (Jp) {
    *Jp << m.fx * iz, 0, -m.fx * P.x() * iz2, 0, m.fy * iz, -m.fy * P.y() * iz2, m.fx * iz, 0,
        -m.fx * P.x() * iz2 + m.bf * iz2;
    *Jp *= inv_sigma;
  }
  return true;
}
}  // namespace

bool reprojection_residual(const ProjectionModel& m, const Pose& T_cam_world, const Eigen::Vector3d& p_world,
                           const Eigen::Vector3d& obs, double inv_sigma, int dim, double* r,
                           Eigen::Matrix<double, 3, 6>* J_pose, Eigen::Matrix<double, 3, 3>* J_point) {
  const Eigen::Matrix3d R = T_cam_world.linear();
  const Eigen::Vector3d P = R * p_world + T_cam_world.translation();
  Eigen::Matrix3d Jp;
  if (!stereo_residual(m, P, obs, inv_sigma, dim, r, (J_pose || J_point) ? &Jp : nullptr)) return false;
  if (!J_pose && !J_point) return true;
  if (J_pose) {
    Eigen::Matrix<double, 3, 6> dP;
    dP.leftCols<3>().setIdentity();
    dP.rightCols<3>() << 0, P.z(), -P.y(), -P.z(), 0, P.x(), P.y(), -P.x(), 0;  // -[P]x
    *J_pose = Jp * dP;
  }
  if (J_point) *J_point = Jp * R;
  return true;
}

bool ba_residual(const ProjectionModel& m, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& p_world,
                 const Eigen::Vector3d& obs, double inv_sigma, int dim, double* r, Eigen::Matrix3d* J_t,
                 Eigen::Matrix3d* J_rot, Eigen::Matrix3d* J_point) {
  const Eigen::Vector3d Rp = R * p_world;
  const Eigen::Vector3d P = Rp + t;
  Eigen::Matrix3d Jp;
  if (!stereo_residual(m, P, obs, inv_sigma, dim, r, (J_t || J_rot || J_point) ? &Jp : nullptr)) return false;
  if (!J_t && !J_rot && !J_point) return true;
  if (dim != 3) Jp.row(2).setZero();
  if (J_t) *J_t = Jp;
  if (J_rot) {
    Eigen::Matrix3d dP;  // d(Exp(phi) R p) / d phi = -[R p]x
    dP << 0, Rp.z(), -Rp.y(), -Rp.z(), 0, Rp.x(), Rp.y(), -Rp.x(), 0;
    *J_rot = Jp * dP;
  }
  if (J_point) *J_point = Jp * R;
  return true;
}

Pose pose_plus(const Pose& T, const Eigen::Matrix<double, 6, 1>& delta) {
  const Eigen::Vector3d phi = delta.tail<3>();
  const double a = phi.norm();
  const Eigen::Matrix3d dR =
      a < 1e-12 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
  Pose out = Pose::Identity();
  out.linear() = dR * T.linear();
  out.translation() = dR * T.translation() + delta.head<3>();
  return out;
}

namespace {

// Pose parameter block: [tx ty tz qx qy qz qw] of T_cam_world.
void pose_to_params(const Pose& T, double* x) {
  const Eigen::Quaterniond q(T.linear());
  x[0] = T.translation().x();
  x[1] = T.translation().y();
  x[2] = T.translation().z();
  x[3] = q.x();
  x[4] = q.y();
  x[5] = q.z();
  x[6] = q.w();
}
Pose params_to_pose(const double* x) {
  Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
  q.normalize();
  Pose T = Pose::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
  return T;
}


}  // namespace

void so3_exp(const Eigen::Vector3d& w, Eigen::Matrix3d& R, Eigen::Matrix3d* Jl) {
  const double th2 = w.squaredNorm();
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  const Eigen::Matrix3d W2 = W * W;
  double a, b, c;  // R = I + a W + b W^2, Jl = I + b W + c W^2
  if (th2 < 1e-12) {  // series to the first order in th^2
    a = 1.0 - th2 / 6.0;
    b = 0.5 - th2 / 24.0;
    c = 1.0 / 6.0 - th2 / 120.0;
  } else {
    const double th = std::sqrt(th2);
    a = std::sin(th) / th;
    b = (1.0 - std::cos(th)) / th2;
    c = (th - std::sin(th)) / (th2 * th);
  }
  R = Eigen::Matrix3d::Identity() + a * W + b * W2;
  if (Jl) *Jl = Eigen::Matrix3d::Identity() + b * W + c * W2;
}

namespace {

// Rotation blocks of the bundle adjustments: a rotation vector w, with
// R = Exp(w) R0 and R0 the keyframe's rotation when the solve starts. w is a
// plain Euclidean block, so Ceres needs no manifold: it would otherwise
// multiply every residual's rotation Jacobian by the block's plus-Jacobian
// and call Plus on every step. Exp(w + d) = Exp(Jl(w) d) Exp(w) to first
// order, so the Jacobian of a residual in w is its left-perturbation Jacobian
// times the left Jacobian Jl(w) of SO(3): exact at any w, and the identity
// at w = 0, where the solve starts.
class RotationVectorCache {
 public:
  explicit RotationVectorCache(std::vector<Eigen::Matrix3d> R0)
      : R0_(std::move(R0)), w_(R0_.size()), R_(R0_.size()), Jl_(R0_.size()) {
    for (auto& w : w_) w.fill(std::numeric_limits<double>::quiet_NaN());
  }
  // R = Exp(w) R0[slot] and Jl(w), converted again only when w changes
  // (Ceres evaluates all residuals of a keyframe at the same values).
  void get(size_t slot, const double* w, const Eigen::Matrix3d*& R, const Eigen::Matrix3d*& Jl) {
    std::array<double, 3>& c = w_[slot];
    if (c[0] != w[0] || c[1] != w[1] || c[2] != w[2]) {  // NaN: never equal
      std::copy(w, w + 3, c.begin());
      Eigen::Matrix3d E;
      so3_exp(Eigen::Vector3d(w[0], w[1], w[2]), E, &Jl_[slot]);
      R_[slot] = E * R0_[slot];
    }
    R = &R_[slot];
    Jl = &Jl_[slot];
  }
  const Eigen::Matrix3d& start(size_t slot) const { return R0_[slot]; }  // R0
  Eigen::Matrix3d rotation(size_t slot, const double* w) const {
    Eigen::Matrix3d E;
    so3_exp(Eigen::Vector3d(w[0], w[1], w[2]), E, nullptr);
    return E * R0_[slot];
  }

 private:
  std::vector<Eigen::Matrix3d> R0_;
  std::vector<std::array<double, 3>> w_;
  std::vector<Eigen::Matrix3d> R_, Jl_;
};

// Rotation matrix of a quaternion block [qx qy qz qw] (normalised here).
Eigen::Matrix3d rotation_of(const double* q) {
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
}

// The two-stage schedule's switch, shared by the BA costs: during the one
// evaluation where `classify` is set, each cost compares its own chi2 with
// the 95 % bound of its kind and disables itself above it (or behind the
// camera), as ORB-SLAM2 drops its outliers between the stages.
struct BaStageSwitch {
  bool classify = false;
  // Real-time global BA: the costs pause while the tracker is inside a frame (FrameGate).
  const FrameGate* gate = nullptr;
  mutable long seen = -1;  // the frame the solve last waited for
  void pass() const {
    if (gate) gate->pass(seen, FrameGate::kMaxWaitMs);
  }
};
// The bundle adjustments' Huber deltas (squared) and their outlier test: the
// 95 % chi2 bounds (kChi2Mono95, kChi2Stereo95).
// r has three rows, the third 0 for a monocular observation.
inline bool ba_outlier(const double* r, int dim) {
  return r[0] * r[0] + r[1] * r[1] + r[2] * r[2] > (dim == 3 ? kChi2Stereo95 : kChi2Mono95);
}

// Parameter blocks: t_cam_world (3), w (3, the rotation vector of
// RotationVectorCache), p_world (3).
// A disabled cost (an outlier, in the refinement stage) contributes a zero
// residual and zero Jacobians: cheaper than removing its residual block,
// which needs Ceres' fast-removal index over every block.
class BaCost final : public ceres::SizedCostFunction<3, 3, 3, 3> {
 public:
  BaCost(const ProjectionModel& m, const Eigen::Vector3d& obs, double inv_sigma, int dim, RotationVectorCache* cache,
         int slot, const BaStageSwitch* stage)
      : m_(m), obs_(obs), s_(inv_sigma), dim_(dim), cache_(cache), slot_(slot), stage_(stage) {}
  bool Evaluate(double const* const* params, double* r, double** J) const override {
    stage_->pass();
    if (!enabled_) {
      std::fill(r, r + 3, 0.0);
      if (J)
        for (int b = 0; b < 3; ++b)
          if (J[b]) std::fill(J[b], J[b] + 9, 0.0);
      return true;
    }
    const Eigen::Map<const Eigen::Vector3d> t(params[0]), p(params[2]);
    const Eigen::Matrix3d *R, *Jl;
    cache_->get(slot_, params[1], R, Jl);
    Eigen::Matrix3d Jt, Jr, Jx;
    const bool want = J != nullptr;
    if (!ba_residual(m_, *R, t, p, obs_, s_, dim_, r, want && J[0] ? &Jt : nullptr, want && J[1] ? &Jr : nullptr,
                     want && J[2] ? &Jx : nullptr) ||
        (stage_->classify && ba_outlier(r, dim_))) {
      if (!stage_->classify) return false;
      enabled_ = false;
      return Evaluate(params, r, J);
    }
    if (!want) return true;
    using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    if (J[0]) Eigen::Map<RowMajor3>{J[0]} = Jt;
    if (J[1]) Eigen::Map<RowMajor3>{J[1]} = Jr * *Jl;
    if (J[2]) Eigen::Map<RowMajor3>{J[2]} = Jx;
    return true;
  }

 private:
  ProjectionModel m_;
  Eigen::Vector3d obs_;
  double s_;
  int dim_;
  RotationVectorCache* cache_;
  int slot_;
  const BaStageSwitch* stage_;
  mutable bool enabled_ = true;  // set off by the stage switch (Ceres evaluates on one thread here)
};

// An observation from a fixed keyframe: its pose is data, not a parameter
// block, so the residual block has the point as its only parameter. Ceres
// would drop constant pose blocks from the solve anyway, but each residual
// block still carried them through every evaluation, and each solve removed
// them from the program and the ordering again.
class BaFixedCost final : public ceres::SizedCostFunction<3, 3> {
 public:
  // R and t (3 doubles) stay valid and constant through the solve.
  BaFixedCost(const ProjectionModel& m, const Eigen::Matrix3d* R, const double* t, const Eigen::Vector3d& obs,
              double inv_sigma, int dim, const BaStageSwitch* stage)
      : m_(m), R_(R), t_(t), obs_(obs), s_(inv_sigma), dim_(dim), stage_(stage) {}
  bool Evaluate(double const* const* params, double* r, double** J) const override {
    stage_->pass();
    if (!enabled_) {
      std::fill(r, r + 3, 0.0);
      if (J && J[0]) std::fill(J[0], J[0] + 9, 0.0);
      return true;
    }
    const Eigen::Map<const Eigen::Vector3d> p(params[0]);
    Eigen::Matrix3d Jx;
    const bool want = J != nullptr && J[0] != nullptr;
    if (!ba_residual(m_, *R_, Eigen::Vector3d(t_[0], t_[1], t_[2]), p, obs_, s_, dim_, r, nullptr, nullptr,
                     want ? &Jx : nullptr) ||
        (stage_->classify && ba_outlier(r, dim_))) {
      if (!stage_->classify) return false;
      enabled_ = false;
      return Evaluate(params, r, J);
    }
    if (want) Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{J[0]} = Jx;
    return true;
  }

 private:
  ProjectionModel m_;
  const Eigen::Matrix3d* R_;
  const double* t_;
  Eigen::Vector3d obs_;
  double s_;
  int dim_;
  const BaStageSwitch* stage_;
  mutable bool enabled_ = true;
};

ProjectionModel model_of(const FrameCamera& c) {
  return {c.camera.fx(), c.camera.fy(), c.camera.cx(), c.camera.cy(), c.bf};
}

// Runs both stages of the BA schedule in one Ceres solve. Ceres evaluates
// the Jacobians after every accepted step, and each solve preprocesses the
// problem again: two solves cost a preprocessing and a Jacobian evaluation
// more than one. So at the Jacobian evaluation that starts the first
// refinement iteration, this removes the Huber loss (the wrappers) and has
// the costs classify themselves (BaStageSwitch); the steps from there on are
// the refinement's. Ceres re-evaluates the cost with every Jacobian, so the
// steps after the switch are judged against the refinement's cost. Also
// stops the solve when `abort` is raised.
class BaSchedule final : public ceres::EvaluationCallback, public ceres::IterationCallback {
 public:
  // The free parameter blocks, which save() copies and finish() puts back:
  // the refinement's tolerance is applied here, not by Ceres (operator()).
  using Blocks = std::vector<std::pair<double*, int>>;
  BaSchedule(int iterations_robust, int iterations_refine, double refine_tolerance, ceres::LossFunctionWrapper* mono,
             ceres::LossFunctionWrapper* stereo, const std::atomic<bool>* abort)
      : robust_(iterations_robust), refine_(iterations_refine), tolerance_(refine_tolerance), mono_(mono),
        stereo_(stereo), abort_(abort) {}
  void set_blocks(Blocks blocks) { blocks_ = std::move(blocks); }
  void PrepareForEvaluation(bool evaluate_jacobians, bool) override {
    stage.pass();  // between two linear solves
    // The Jacobians of iteration k are evaluated before its callback, so
    // this evaluation belongs to iteration done_ + 1; the parameter blocks
    // hold the robust stage's solution.
    if (evaluate_jacobians && !switched_ && refine_ > 0 && done_ + 1 >= robust_) switch_to_refinement();
    stage.classify = classify_next_;
    if (classify_next_) save();
    classify_next_ = false;
  }
  // Needs Solver::Options::update_state_every_iteration (the parameter
  // blocks hold the iteration's point).
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    done_ = s.iteration;
    if (abort_ && abort_->load()) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    if (switched_ && s.iteration > switch_iteration_) {
      // A refinement step. Ceres' function tolerance would end the solve
      // without taking a step that lowers the cost by less than the
      // tolerance; the robust stage keeps Ceres' own (smaller) one, so the
      // refinement's is applied here: such a step is undone after the solve.
      const double before = s.step_is_successful ? s.cost + s.cost_change : s.cost;
      if (std::abs(s.cost_change) <= tolerance_ * before) {
        restore_ = s.step_is_successful;
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
      if (s.step_is_successful) save();
    }
    return ceres::SOLVER_CONTINUE;
  }
  // The switch where the solve ended before reaching it (the robust stage
  // converged, or it had no iterations): the next evaluation classifies.
  void switch_to_refinement() {
    switched_ = true;
    switch_iteration_ = done_ + 1;
    mono_->Reset(nullptr, ceres::DO_NOT_TAKE_OWNERSHIP);
    stereo_->Reset(nullptr, ceres::DO_NOT_TAKE_OWNERSHIP);
    classify_next_ = true;
  }
  // After a solve: puts back the point before an undone refinement step.
  void finish() {
    if (restore_)
      for (size_t b = 0, o = 0; b < blocks_.size(); o += blocks_[b].second, ++b)
        std::copy(saved_.begin() + o, saved_.begin() + o + blocks_[b].second, blocks_[b].first);
    restore_ = false;
  }
  void restart() { done_ = -1; switch_iteration_ = 0; }  // before a second solve
  bool switched() const { return switched_; }
  BaStageSwitch stage;

 private:
  void save() {
    saved_.clear();
    for (const auto& [p, n] : blocks_) saved_.insert(saved_.end(), p, p + n);
  }
  int robust_, refine_;
  double tolerance_;
  ceres::LossFunctionWrapper *mono_, *stereo_;
  const std::atomic<bool>* abort_;
  Blocks blocks_;
  std::vector<double> saved_;
  int done_ = -1;              // the last iteration whose callback ran
  int switch_iteration_ = 0;   // the iteration whose Jacobians were the refinement's first
  bool switched_ = false, classify_next_ = false, restore_ = false;
};

// One observation of a BA problem: keyframe slot, point slot, keypoint index.
struct BaObs {
  int kf_i, pt_i, idx, dim;
  Eigen::Vector3d z;
  double s;
};

// Two-stage bundle adjustment shared by local and global BA (ORB-SLAM2's
// schedule): Huber-robust iterations, chi2 outlier classification, then
// iterations without the loss and without the outliers, classified again;
// both stages in one Ceres solve (BaSchedule).
// Poses kf_x with kf_fixed set stay constant. `outlier` gets one flag per
// observation (chi2 above the 95% bound, or behind the camera).
struct SolveBaStats {
  int iterations = 0;
  double setup_ms = 0, evaluate_ms = 0, linear_ms = 0;
};
void solve_ba(const ProjectionModel& model, const std::vector<BaObs>& obs, std::vector<std::array<double, 7>>& kf_x,
              const std::vector<char>& kf_fixed, std::vector<std::array<double, 3>>& pt_x, int iterations_robust,
              int iterations_refine, double refine_tolerance, const std::atomic<bool>* abort,
              std::vector<char>& outlier, SolveBaStats* stats = nullptr, const FrameGate* gate = nullptr) {
  ceres::HuberLoss huber_mono(std::sqrt(kChi2Mono95)), huber_stereo(std::sqrt(kChi2Stereo95));
  // One problem for both stages: the refinement drops the loss (the wrappers
  // are reset to none) and disables the outliers' costs, instead of
  // building the problem again.
  ceres::LossFunctionWrapper loss_mono(&huber_mono, ceres::DO_NOT_TAKE_OWNERSHIP);
  ceres::LossFunctionWrapper loss_stereo(&huber_stereo, ceres::DO_NOT_TAKE_OWNERSHIP);
  BaSchedule schedule(iterations_robust, iterations_refine, refine_tolerance, &loss_mono, &loss_stereo, abort);
  schedule.stage.gate = gate;
  // Rotations as rotation vectors about the starting rotations (see
  // RotationVectorCache); written back into kf_x's quaternions at the end.
  std::vector<Eigen::Matrix3d> R0(kf_x.size());
  for (size_t k = 0; k < kf_x.size(); ++k) R0[k] = rotation_of(kf_x[k].data() + 3);
  RotationVectorCache rotations(std::move(R0));
  std::vector<std::array<double, 3>> kf_w(kf_x.size(), {0.0, 0.0, 0.0});
  // Fixed keyframes enter as data (BaFixedCost): their starting rotation in
  // the cache and their translation in kf_x, which the solve leaves alone.
  // chunked, and stable: the problem keeps pointers into them; slot[i] is
  // observation i's cost in the deque of its kind.
  std::deque<BaCost> costs;
  std::deque<BaFixedCost> fixed_costs;
  std::vector<int> slot(obs.size());
  // The set-up and the tear-down allocate and free a block or more per
  // observation (with glibc's malloc, in the heap the tracker allocates
  // from): in real time, they pause while the tracker is inside a frame, as
  // the costs do.
  for (size_t i = 0; i < obs.size(); ++i) {
    if (i % 256 == 0) schedule.stage.pass();
    const auto& ob = obs[i];
    if (kf_fixed[ob.kf_i]) {
      slot[i] = static_cast<int>(fixed_costs.size());
      fixed_costs.emplace_back(model, &rotations.start(ob.kf_i), kf_x[ob.kf_i].data(), ob.z, ob.s, ob.dim,
                               &schedule.stage);
    } else {
      slot[i] = static_cast<int>(costs.size());
      costs.emplace_back(model, ob.z, ob.s, ob.dim, &rotations, ob.kf_i, &schedule.stage);
    }
  }
  outlier.assign(obs.size(), 0);
  ceres::Problem::Options po;
  po.evaluation_callback = &schedule;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  // The blocks are built here from checked inputs (sizes fixed by BaCost,
  // each parameter block added once per residual): skip Ceres' per-block
  // checks, which cost about as much as adding the block.
  po.disable_all_safety_checks = true;
  ceres::Problem problem(po);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  std::vector<char> kf_used(kf_x.size(), 0), pt_used(pt_x.size(), 0);
  for (size_t i = 0; i < obs.size(); ++i) {
    if (i % 256 == 0) schedule.stage.pass();
    const auto& ob = obs[i];
    ceres::LossFunction* loss = ob.dim == 3 ? &loss_stereo : &loss_mono;
    double* p = pt_x[ob.pt_i].data();
    if (kf_fixed[ob.kf_i]) {
      problem.AddResidualBlock(&fixed_costs[slot[i]], loss, p);
    } else {
      double* t = kf_x[ob.kf_i].data();
      double* q = kf_w[ob.kf_i].data();
      problem.AddResidualBlock(&costs[slot[i]], loss, t, q, p);
      if (!kf_used[ob.kf_i]) {
        ordering->AddElementToGroup(t, 1);
        ordering->AddElementToGroup(q, 1);
      }
    }
    kf_used[ob.kf_i] = 1;
    if (!pt_used[ob.pt_i]) {
      pt_used[ob.pt_i] = 1;
      ordering->AddElementToGroup(p, 0);
    }
  }
  const int n_cams = static_cast<int>(std::count(kf_used.begin(), kf_used.end(), 1));
  {
    BaSchedule::Blocks blocks;
    for (size_t k = 0; k < kf_x.size(); ++k)
      if (kf_used[k] && !kf_fixed[k]) {
        blocks.emplace_back(kf_x[k].data(), 3);
        blocks.emplace_back(kf_w[k].data(), 3);
      }
    for (size_t p = 0; p < pt_x.size(); ++p)
      if (pt_used[p]) blocks.emplace_back(pt_x[p].data(), 3);
    schedule.set_blocks(std::move(blocks));
  }
  auto solve = [&](int iterations, double function_tolerance) {
    ceres::Solver::Options so;
    // Dense Schur up to a few dozen cameras; beyond that the reduced camera
    // matrix is sparse (a long trajectory) and a sparse Schur pays off.
    so.linear_solver_type = ceres::DENSE_SCHUR;
    if (n_cams > 60 && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE))
      so.linear_solver_type = ceres::SPARSE_SCHUR;
    // Ceres changes an ordering only to remove the constant and unused
    // blocks from it, and this problem has none.
    so.linear_solver_ordering = ordering;
    so.max_num_iterations = iterations;
    // Levenberg-Marquardt damps with diag(J^T J), which makes its steps
    // invariant to a column scaling of J: Jacobi scaling would only
    // rescale the columns of every Jacobian, at a cost and to no effect.
    so.jacobi_scaling = false;
    so.function_tolerance = function_tolerance;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    so.callbacks.push_back(&schedule);
    so.update_state_every_iteration = true;  // the schedule's snapshots read the blocks
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    schedule.finish();
    if (stats) {
      stats->iterations += static_cast<int>(summary.iterations.size()) - 1;
      stats->setup_ms += 1e3 * summary.preprocessor_time_in_seconds;
      stats->evaluate_ms += 1e3 * (summary.residual_evaluation_time_in_seconds + summary.jacobian_evaluation_time_in_seconds);
      stats->linear_ms += 1e3 * summary.linear_solver_time_in_seconds;
    }
  };
  // Both stages in one solve; the robust stage keeps Ceres' default
  // function tolerance, the refinement has one step by default (see
  // LocalBaOptions::iterations_refine).
  if (iterations_robust + iterations_refine > 0) solve(iterations_robust + iterations_refine, 1e-6);
  // The robust stage converged before the switch: the refinement is a solve
  // of its own, from the classification at the robust solution.
  if (iterations_refine > 0 && !schedule.switched() && !(abort && abort->load())) {
    schedule.restart();
    schedule.switch_to_refinement();
    solve(iterations_refine, refine_tolerance);
  }
  std::vector<Pose> T(kf_x.size());
  for (size_t k = 0; k < kf_x.size(); ++k)
    if (kf_used[k]) {
      T[k].linear() = rotations.rotation(k, kf_w[k].data());
      T[k].translation() = Eigen::Vector3d(kf_x[k][0], kf_x[k][1], kf_x[k][2]);
    }
  for (size_t i = 0; i < obs.size(); ++i) {
    const auto& ob = obs[i];
    double r[3];
    const Eigen::Vector3d p(pt_x[ob.pt_i][0], pt_x[ob.pt_i][1], pt_x[ob.pt_i][2]);
    outlier[i] = !reprojection_residual(model, T[ob.kf_i], p, ob.z, ob.s, ob.dim, r, nullptr, nullptr) ||
                 ba_outlier(r, ob.dim);
  }
  for (size_t k = 0; k < kf_x.size(); ++k)
    if (kf_used[k] && !kf_fixed[k]) pose_to_params(T[k], kf_x[k].data());
  schedule.stage.pass();  // the problem is freed on return
}

}  // namespace

namespace {

// The pose-only problem's Levenberg-Marquardt, with the step control and
// stopping rules of Ceres' default trust-region solver (initial radius 1e4,
// damping by diag(J^T J), the same tolerances), but on a fixed 6x6 system
// built in one pass: Ceres' per-solve set-up cost more than the solve.
// Huber residuals are scaled by sqrt(rho'), as Ceres' corrector does where
// rho'' <= 0 (all of Huber's range).
//
// The parameters are x = [rho, w]: T(x) q = Exp(w) q + rho, with q a point
// in the starting camera frame, so rotations turn about the camera's centre
// at the start, as the left SE(3) update of pose_plus does. Each residual's rotation Jacobian is taken
// for a left perturbation of Exp(w) and the normal equations are turned to w
// once per evaluation, through the left Jacobian Jl(w) of SO(3), instead of
// once per residual.
class PoseLm {
 public:
  struct Residual {
    Eigen::Vector3d q;  // the point in the starting camera frame
    Eigen::Vector3d z;  // observed u, v, u_right
    double inv_sigma;
    int dim;            // 3 (with depth) or 2
    double huber = 0;   // Huber delta; 0: plain least squares
  };

  PoseLm(const ProjectionModel& m, const std::vector<Residual>& residuals, int max_iterations,
         const std::vector<DepthPair>* planes = nullptr, double plane_huber = 0)
      : m_(m), res_(residuals), planes_(planes), plane_huber_(plane_huber), max_iterations_(max_iterations) {}

  // Minimises from x in place; returns false (x unchanged) when the starting
  // point cannot be evaluated (a point behind the camera), as Ceres does.
  bool solve(double* x) {
    Eigen::Matrix<double, 6, 6> H;
    Eigen::Matrix<double, 6, 1> g;
    double cost;
    if (!evaluate(x, &cost, &H, &g)) return false;
    double radius = 1e4, decrease = 2.0;
    for (int it = 0; it < max_iterations_; ++it) {
      if (g.cwiseAbs().maxCoeff() <= 1e-10) break;  // gradient tolerance
      Eigen::Matrix<double, 6, 6> A = H;
      for (int k = 0; k < 6; ++k) A(k, k) += std::clamp(H(k, k), 1e-6, 1e32) / radius;
      const Eigen::Matrix<double, 6, 1> dx = -A.ldlt().solve(g);
      // The model's predicted decrease, from the scaled linearisation.
      const double model_decrease = -(g.dot(dx) + 0.5 * dx.dot(H * dx));
      double x_new[6];
      for (int k = 0; k < 6; ++k) x_new[k] = x[k] + dx[k];
      double new_cost;
      Eigen::Matrix<double, 6, 6> H_new;
      Eigen::Matrix<double, 6, 1> g_new;
      const bool valid = dx.allFinite() && model_decrease > 0 && evaluate(x_new, &new_cost, &H_new, &g_new);
      if (valid && (cost - new_cost) / model_decrease > 1e-3) {
        const double rho = (cost - new_cost) / model_decrease;
        const double x_norm = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(x).norm();
        const double change = cost - new_cost;
        std::copy(x_new, x_new + 6, x);
        radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)));
        decrease = 2.0;
        const double old_cost = cost;
        cost = new_cost;
        H = H_new;
        g = g_new;
        if (std::abs(change) <= 1e-6 * old_cost) break;          // function tolerance
        if (dx.norm() <= 1e-8 * (x_norm + 1e-8)) break;           // parameter tolerance
      } else {
        radius /= decrease;
        decrease *= 2.0;
        if (radius < 1e-32) break;
      }
    }
    return true;
  }

 private:
  // Adds 0.5 rho(sq) of a residual with squared norm sq to the cost and
  // returns its IRLS weight (Huber with threshold delta; 0: plain squares).
  static double huber_weight(double sq, double delta, double* cost) {
    if (delta > 0 && sq > delta * delta) {
      const double n = std::sqrt(sq);
      *cost += 0.5 * (2.0 * delta * n - delta * delta);
      return delta / n;
    }
    *cost += 0.5 * sq;
    return 1.0;
  }

  // Cost 0.5 sum rho(|r|^2), and the normal equations of the scaled
  // residuals. False when a point is behind the camera.
  bool evaluate(const double* x, double* cost, Eigen::Matrix<double, 6, 6>* H, Eigen::Matrix<double, 6, 1>* g) const {
    Eigen::Matrix3d R, Jl;
    so3_exp(Eigen::Vector3d(x[3], x[4], x[5]), R, &Jl);
    const Eigen::Vector3d t(x[0], x[1], x[2]);
    Eigen::Matrix<double, 6, 6> Hl = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> gl = Eigen::Matrix<double, 6, 1>::Zero();
    *cost = 0;
    for (const Residual& e : res_) {
      const Eigen::Vector3d Rq = R * e.q;
      const Eigen::Vector3d P = Rq + t;
      if (P.z() <= 1e-6) return false;
      const double iz = 1.0 / P.z(), iz2 = iz * iz, s = e.inv_sigma;
      const double u = m_.fx * P.x() * iz + m_.cx;
      const double v = m_.fy * P.y() * iz + m_.cy;
      const double r[3] = {(u - e.z.x()) * s, (v - e.z.y()) * s, (u - m_.bf * iz - e.z.z()) * s};
      const double sq = r[0] * r[0] + r[1] * r[1] + (e.dim == 3 ? r[2] * r[2] : 0.0);
      const double w = huber_weight(sq, e.huber, cost);
      // Rows of d(u, v, u_right)/dP, scaled; a row j gives the translation
      // Jacobian j and the left-rotation Jacobian j (-[Rq]x) = Rq x j.
      const Eigen::Vector3d rows[3] = {Eigen::Vector3d(m_.fx * iz, 0, -m_.fx * P.x() * iz2) * s,
                                       Eigen::Vector3d(0, m_.fy * iz, -m_.fy * P.y() * iz2) * s,
                                       Eigen::Vector3d(m_.fx * iz, 0, (m_.bf - m_.fx * P.x()) * iz2) * s};
      for (int k = 0; k < e.dim; ++k) {
        Eigen::Matrix<double, 6, 1> J;
        J << rows[k], Rq.cross(rows[k]);
        Hl.noalias() += (w * J) * J.transpose();
        gl.noalias() += (w * r[k]) * J;
      }
    }
    // Point-to-plane rows: r = s n . (R q + t - y), the measured normal n fixed.
    if (planes_)
      for (const DepthPair& e : *planes_) {
        const Eigen::Vector3d Rq = R * e.q;
        const double r = e.inv_sigma * e.n.dot(Rq + t - e.y);
        const double w = huber_weight(r * r, plane_huber_, cost);
        Eigen::Matrix<double, 6, 1> J;
        J << e.inv_sigma * e.n, Rq.cross(e.inv_sigma * e.n);
        Hl.noalias() += (w * J) * J.transpose();
        gl.noalias() += (w * r) * J;
      }
    Eigen::Matrix<double, 6, 6> B = Eigen::Matrix<double, 6, 6>::Identity();
    B.bottomRightCorner<3, 3>() = Jl;
    H->noalias() = B.transpose() * Hl * B;
    g->noalias() = B.transpose() * gl;
    return true;
  }

  ProjectionModel m_;
  const std::vector<Residual>& res_;
  const std::vector<DepthPair>* planes_;
  double plane_huber_;
  int max_iterations_;
};

}  // namespace

int optimize_pose(Frame& frame, const PoseOptimizationOptions& o, int* depth_pairs) {
  const ProjectionModel m = model_of(*frame.cam);
  const auto& pyr = frame.cam->pyramid;
  struct Obs {
    int idx;
    PoseLm::Residual r;
    Eigen::Vector3d p;  // the point in the world
  };
  // The pose as t (3) and a rotation vector w (3) about the starting
  // rotation: no manifold (see PoseLm).
  const Pose T0 = frame.T_cam_world;
  std::vector<Obs> obs;
  for (size_t i = 0; i < frame.size(); ++i) {
    const MapPointPtr& mp = frame.points[i];
    if (!mp || mp->bad) continue;
    const int dim = frame.features.depth_m[i] > 0 ? 3 : 2;
    const Eigen::Vector3d z(frame.features.px[i].x(), frame.features.px[i].y(), frame.features.u_right[i]);
    const double s = std::sqrt(pyr.inv_sigma2[frame.features.octave[i]]);
    obs.push_back({static_cast<int>(i), {T0 * mp->p_world, z, s, dim}, mp->p_world});
    frame.outlier[i] = 0;
  }
  if (obs.size() < 3) return 0;
  double x[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};  // rho, w
  auto pose = [&] {
    Pose dT = Pose::Identity();
    Eigen::Matrix3d E;
    so3_exp(Eigen::Vector3d(x[3], x[4], x[5]), E, nullptr);
    dT.linear() = E;
    dT.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
    return Pose(dT * T0);
  };
  const double huber_mono = std::sqrt(o.chi2_mono), huber_stereo = std::sqrt(o.chi2_stereo);
  int inliers = 0;
  std::vector<PoseLm::Residual> residuals;
  residuals.reserve(obs.size());
  std::vector<DepthPair> planes;
  if (depth_pairs) *depth_pairs = 0;
  for (int round = 0; round < o.rounds; ++round) {
    const bool robust = round < 2;
    residuals.clear();
    for (auto& ob : obs) {
      if (frame.outlier[ob.idx]) continue;
      residuals.push_back(ob.r);
      residuals.back().huber = robust ? (ob.r.dim == 3 ? huber_stereo : huber_mono) : 0.0;
    }
    if (residuals.size() < 3) break;
    planes.clear();
    if (o.depth) {
      planes = associate(*o.depth, pose(), T0);
      if (static_cast<int>(planes.size()) < o.depth->min_pairs) planes.clear();
      if (depth_pairs) *depth_pairs = static_cast<int>(planes.size());
    }
    PoseLm(m, residuals, o.iterations_per_round, planes.empty() ? nullptr : &planes,
           o.depth ? o.depth->huber : 0.0)
        .solve(x);
    // Re-classify every observation, so earlier outliers can come back.
    const Pose T = pose();
    inliers = 0;
    for (auto& ob : obs) {
      double r[3];
      bool ok = reprojection_residual(m, T, ob.p, ob.r.z, ob.r.inv_sigma, ob.r.dim, r, nullptr, nullptr);
      double chi2 = ok ? r[0] * r[0] + r[1] * r[1] + (ob.r.dim == 3 ? r[2] * r[2] : 0.0) : 1e18;
      const bool out = chi2 > (ob.r.dim == 3 ? o.chi2_stereo : o.chi2_mono);
      frame.outlier[ob.idx] = out;
      if (!out) ++inliers;
    }
    if (inliers < 10) break;
  }
  // Re-orthonormalised (through a unit quaternion): the frame's pose seeds
  // the next frame's prediction, and products of slightly non-orthogonal
  // rotations would compound from frame to frame.
  Pose T = pose();
  T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  frame.T_cam_world = T;
  return inliers;
}

LocalBaStats local_bundle_adjustment(KeyFrame* kf, Map& map, const LocalBaOptions& o, const std::atomic<bool>* abort) {
  LocalBaStats st;
  std::vector<KeyFrame*> kfs;        // local first, then fixed
  std::vector<MapPointPtr> pts;
  std::vector<BaObs> obs;
  std::vector<std::array<double, 7>> kf_x;
  std::vector<std::array<double, 3>> pt_x;
  std::vector<char> kf_fixed;
  ProjectionModel model{};
  {
    std::lock_guard<std::mutex> lock(map.mutex);
    if (kf->bad) return st;
    model = model_of(*kf->cam);
    std::unordered_map<KeyFrame*, int> kf_index;
    kfs.push_back(kf);
    for (KeyFrame* c : kf->best_covisibles(o.max_local_keyframes - 1)) kfs.push_back(c);
    for (size_t i = 0; i < kfs.size(); ++i) kf_index[kfs[i]] = static_cast<int>(i);
    st.local_keyframes = static_cast<int>(kfs.size());
    std::unordered_map<MapPoint*, int> pt_index;
    for (size_t k = 0; k < static_cast<size_t>(st.local_keyframes); ++k)
      for (const MapPointPtr& mp : kfs[k]->points)
        if (mp && !mp->bad && !pt_index.count(mp.get())) {
          pt_index[mp.get()] = static_cast<int>(pts.size());
          pts.push_back(mp);
        }
    // Fixed keyframes: those seeing the most local points, at most max_fixed.
    {
      std::map<int, int> shared;  // keyframe id -> local points seen
      std::unordered_map<int, KeyFrame*> by_id;
      for (const auto& mp : pts)
        for (const auto& [okf, idx] : mp->observations)
          if (!okf->bad && !kf_index.count(okf)) {
            ++shared[okf->id];
            by_id[okf->id] = okf;
          }
      std::vector<std::pair<int, int>> order;
      for (const auto& [id, n] : shared) order.emplace_back(-n, id);
      std::sort(order.begin(), order.end());
      for (size_t i = 0; i < order.size() && static_cast<int>(i) < o.max_fixed_keyframes; ++i) {
        KeyFrame* f = by_id[order[i].second];
        kf_index[f] = static_cast<int>(kfs.size());
        kfs.push_back(f);
      }
    }
    for (size_t p = 0; p < pts.size(); ++p) {
      // A point seen by a single keyframe of the window carries no
      // information about the poses (it would just follow its one view): skip it.
      int in_window = 0;
      for (const auto& ob : pts[p]->observations) in_window += !ob.first->bad && kf_index.count(ob.first);
      if (in_window < 2) continue;
      for (const auto& [okf, idx] : pts[p]->observations) {
        if (okf->bad) continue;
        auto it = kf_index.find(okf);
        if (it == kf_index.end()) continue;
        const int ki = it->second;
        const int dim = okf->features.depth_m[idx] > 0 ? 3 : 2;
        obs.push_back({ki, static_cast<int>(p), idx, dim,
                       Eigen::Vector3d(okf->features.px[idx].x(), okf->features.px[idx].y(), okf->features.u_right[idx]),
                       std::sqrt(okf->cam->pyramid.inv_sigma2[okf->features.octave[idx]])});
      }
    }
    kf_x.resize(kfs.size());
    kf_fixed.assign(kfs.size(), 0);
    for (size_t k = 0; k < kfs.size(); ++k) {
      pose_to_params(kfs[k]->T_cam_world(), kf_x[k].data());
      kf_fixed[k] = static_cast<int>(k) >= st.local_keyframes || kfs[k]->map_origin;
    }
    pt_x.resize(pts.size());
    for (size_t p = 0; p < pts.size(); ++p)
      for (int c = 0; c < 3; ++c) pt_x[p][c] = pts[p]->p_world[c];
  }
  st.fixed_keyframes = static_cast<int>(kfs.size()) - st.local_keyframes;
  st.points = static_cast<int>(pts.size());
  st.observations = static_cast<int>(obs.size());
  if (pts.empty() || obs.empty()) return st;
  // With no fixed keyframe the gauge is free: fix the oldest local one.
  if (std::none_of(kf_fixed.begin(), kf_fixed.end(), [](char c) { return c; })) {
    size_t oldest = 0;
    for (size_t k = 1; k < kfs.size(); ++k)
      if (kfs[k]->id < kfs[oldest]->id) oldest = k;
    kf_fixed[oldest] = 1;
  }

  Stopwatch sw;
  std::vector<char> outlier;
  SolveBaStats ss;
  solve_ba(model, obs, kf_x, kf_fixed, pt_x, o.iterations_robust, o.iterations_refine, o.refine_tolerance, abort, outlier,
           &ss);
  st.solve_ms = sw.elapsed_ms();
  st.iterations = ss.iterations;
  st.setup_ms = ss.setup_ms;
  st.evaluate_ms = ss.evaluate_ms;
  st.linear_ms = ss.linear_ms;

  std::lock_guard<std::mutex> lock(map.mutex);
  for (size_t i = 0; i < obs.size(); ++i) {
    if (!outlier[i]) continue;
    const MapPointPtr& mp = pts[obs[i].pt_i];
    KeyFrame* okf = kfs[obs[i].kf_i];
    if (mp->bad || okf->bad) continue;
    auto it = mp->observations.find(okf);
    if (it == mp->observations.end() || it->second != obs[i].idx) continue;
    Map::erase_observation(mp, okf);
    ++st.outliers_removed;
    if (mp->observations.empty()) map.erase_point(mp);
  }
  for (int k = 0; k < st.local_keyframes; ++k)
    if (!kf_fixed[k] && !kfs[k]->bad) kfs[k]->set_pose(params_to_pose(kf_x[k].data()));
  for (size_t p = 0; p < pts.size(); ++p) {
    if (pts[p]->bad) continue;
    pts[p]->p_world = Eigen::Vector3d(pt_x[p][0], pt_x[p][1], pt_x[p][2]);
    pts[p]->update_normal_and_depth();
  }
  return st;
}

namespace {
// Map points read per slice of the global BA's set-up.
constexpr int kSetupSlicePoints = 1000;

// What the global BA writes back into one solved point, computed off the lock.
struct SolvedPoint {
  KeyFrame* ref = nullptr;  // ref_kf at the set-up
  size_t n_obs = 0;         // its observations then
  int obs_begin = 0, obs_end = 0;  // its rows of the problem's observations
  int ref_obs = -1;         // the row of ref's observation (-1: ref not observed in the problem)
  bool exact = false;       // normal and range below are valid
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double min_distance = 0, max_distance = 0;
};
}  // namespace

GlobalBaStats global_bundle_adjustment(Map& map, const GlobalBaOptions& o) {
  GlobalBaStats st;
  // The set-up and the write-back hold map.mutex in slices (SlicedMapLock),
  // so that a tracker running beside the BA gets in between them. Other
  // writers (local mapping) are held meanwhile.
  if (o.unlocked && o.pause_writers) o.pause_writers();
  bool writers_paused = o.unlocked && o.pause_writers;
  auto resume = [&] {
    if (writers_paused && o.resume_writers) o.resume_writers();
    writers_paused = false;
  };
  SlicedMapLock hold(map);
  std::vector<KeyFrame*> kfs;
  for (KeyFrame* kf : map.keyframes())
    if (o.map_id < 0 || kf->map_id == o.map_id) kfs.push_back(kf);
  if (kfs.size() < 2) {
    hold.unlock("the global BA's set-up");
    resume();
    return st;
  }
  const int last_kf_id = map.max_keyframe_id();
  std::vector<int> kf_index(last_kf_id + 1, -1);  // by keyframe id
  for (size_t k = 0; k < kfs.size(); ++k) kf_index[kfs[k]->id] = static_cast<int>(k);
  auto index_of = [&](const KeyFrame* kf) { return kf->id <= last_kf_id ? kf_index[kf->id] : -1; };
  std::vector<MapPointPtr> pts;
  std::vector<SolvedPoint> solved_pt;
  std::vector<MapPointPtr> followers;  // seen by fewer than two keyframes of the problem: follow their reference
  std::vector<BaObs> obs;
  const long first_new_point_id = map.points().empty() ? 0 : map.points().rbegin()->first + 1;
  // Reserved up front (a bound: every keypoint slot of the problem's
  // keyframes): a vector of every observation growing inside a slice would
  // copy itself there.
  {
    size_t slots = 0;
    for (const KeyFrame* kf : kfs) slots += kf->points.size();
    obs.reserve(slots);
    pts.reserve(map.num_points());
    solved_pt.reserve(map.num_points());
  }
  for (long next = 0; next < first_new_point_id;) {
    auto it = map.points().lower_bound(next);
    for (int n = 0; it != map.points().end() && it->first < first_new_point_id && n < kSetupSlicePoints; ++it, ++n) {
      const MapPointPtr& mp = it->second;
      if (mp->bad) continue;
      int live = 0;
      for (const auto& ob : mp->observations) live += !ob.first->bad && index_of(ob.first) >= 0;
      // A point seen once only follows its single view: no pose information.
      if (live < 2) {
        if (o.unlocked) followers.push_back(mp);
        continue;
      }
      const int p = static_cast<int>(pts.size());
      pts.push_back(mp);
      SolvedPoint sp;
      sp.ref = mp->ref_kf;
      sp.n_obs = mp->observations.size();
      sp.obs_begin = static_cast<int>(obs.size());
      for (const auto& [kf, idx] : mp->observations) {
        if (kf->bad) continue;
        const int k = index_of(kf);
        if (k < 0) {
          sp.ref_obs = -2;  // an observer outside the problem: recomputed on the lock
          continue;
        }
        if (kf == mp->ref_kf && sp.ref_obs == -1) sp.ref_obs = static_cast<int>(obs.size());
        const int dim = kf->features.depth_m[idx] > 0 ? 3 : 2;
        obs.push_back({k, p, idx, dim,
                       Eigen::Vector3d(kf->features.px[idx].x(), kf->features.px[idx].y(), kf->features.u_right[idx]),
                       std::sqrt(kf->cam->pyramid.inv_sigma2[kf->features.octave[idx]])});
      }
      sp.obs_end = static_cast<int>(obs.size());
      solved_pt.push_back(sp);
    }
    next = it == map.points().end() || it->first >= first_new_point_id ? first_new_point_id : it->first;
    hold.next_slice("the global BA's set-up");
  }
  st.keyframes = static_cast<int>(kfs.size());
  st.points = static_cast<int>(pts.size());
  st.observations = static_cast<int>(obs.size());
  if (obs.empty()) {
    hold.unlock("the global BA's set-up");
    resume();
    st.longest_lock_ms = hold.longest_slice_ms();
    st.longest_lock_slice = hold.longest_slice();
  st.longest_lock_cpu_ms = hold.longest_slice_cpu_ms();
    return st;
  }
  const ProjectionModel model = model_of(*kfs.front()->cam);
  const ScalePyramid& pyramid = kfs.front()->cam->pyramid;
  std::vector<std::array<double, 7>> kf_x(kfs.size());
  std::vector<char> kf_fixed(kfs.size(), 0);
  std::vector<Pose> before(kfs.size());
  for (size_t k = 0; k < kfs.size(); ++k) {
    before[k] = kfs[k]->T_cam_world();
    pose_to_params(before[k], kf_x[k].data());
  }
  // The oldest live keyframe of each map segment (normally its origin) fixes
  // that segment's gauge: segments share no observation.
  {
    std::set<int> seen;
    for (size_t k = 0; k < kfs.size(); ++k)
      if (seen.insert(kfs[k]->map_id).second) kf_fixed[k] = 1;
  }
  std::vector<std::array<double, 3>> pt_x(pts.size());
  for (size_t p = 0; p < pts.size(); ++p)
    for (int c = 0; c < 3; ++c) pt_x[p][c] = pts[p]->p_world[c];
  // The octave of each point's reference observation (the problem keeps the keypoint index only).
  std::vector<int> ref_level(pts.size(), 0);
  for (size_t p = 0; p < pts.size(); ++p)
    if (solved_pt[p].ref_obs >= 0) {
      const BaObs& ob = obs[solved_pt[p].ref_obs];
      ref_level[p] = kfs[ob.kf_i]->features.octave[ob.idx];
    }
  const int newest_id = kfs.back()->id;
  auto chi2_sum = [&](const std::vector<char>* skip) {
    double sum = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      if (skip && (*skip)[i]) continue;
      const auto& ob = obs[i];
      double r[3];
      const Eigen::Vector3d p(pt_x[ob.pt_i][0], pt_x[ob.pt_i][1], pt_x[ob.pt_i][2]);
      if (reprojection_residual(model, params_to_pose(kf_x[ob.kf_i].data()), p, ob.z, ob.s, ob.dim, r, nullptr, nullptr))
        sum += r[0] * r[0] + r[1] * r[1] + (ob.dim == 3 ? r[2] * r[2] : 0.0);
    }
    return sum;
  };
  // Unlocked: the solve runs on the snapshot, beside the tracker and local mapping.
  if (o.unlocked) {
    hold.unlock("the global BA's set-up");
    resume();
  }
  Stopwatch sw;
  std::vector<char> outlier;
  double after = 0;
  std::vector<Pose> pose(kfs.size());
  std::vector<Eigen::Vector3d> centre(kfs.size());
  const FrameGate* gate = o.unlocked ? o.yield_to : nullptr;
  auto off_the_lock = [&] {
    solve_ba(model, obs, kf_x, kf_fixed, pt_x, o.iterations_robust, o.iterations_refine, o.refine_tolerance, nullptr,
             outlier, nullptr, gate);
    st.solve_ms = sw.elapsed_ms();
    st.outliers = static_cast<int>(std::count(outlier.begin(), outlier.end(), 1));
    // Mean chi2 of the final inliers, before and after (same set, for a fair comparison).
    after = chi2_sum(&outlier);
    // The solution and what follows from it, off the lock: poses, camera
    // centres, and each point's normal and distance range (as
    // update_normal_and_depth computes them).
    for (size_t k = 0; k < kfs.size(); ++k) {
      pose[k] = kf_fixed[k] ? before[k] : params_to_pose(kf_x[k].data());
      centre[k] = pose[k].inverse().translation();
    }
    {
      std::vector<Eigen::Vector3d> c;
      long seen = -1;
      for (size_t p = 0; p < pts.size(); ++p) {
        if (gate && p % 256 == 0) gate->pass(seen, FrameGate::kMaxWaitMs);
        SolvedPoint& sp = solved_pt[p];
        if (sp.ref_obs < 0) continue;
        c.clear();
        for (int i = sp.obs_begin; i < sp.obs_end; ++i) c.push_back(centre[obs[i].kf_i]);
        const Eigen::Vector3d x(pt_x[p][0], pt_x[p][1], pt_x[p][2]);
        sp.exact = MapPoint::normal_and_depth(x, c.data(), c.size(), centre[obs[sp.ref_obs].kf_i], ref_level[p], pyramid,
                                              sp.normal, sp.min_distance, sp.max_distance);
      }
    }
  };
  if (gate) run_at_lowest_priority(off_the_lock);
  else off_the_lock();
  if (o.unlocked) {
    if (o.pause_writers) o.pause_writers();
    writers_paused = o.pause_writers != nullptr;
    hold.lock();
  }
  // The write-back, one slice: poses and points together (the tracker never
  // sees one without the other). World-frame motion of each solved keyframe:
  // x -> T_wc_after * T_cw_before * x.
  std::unordered_map<const KeyFrame*, Pose> motion;
  for (size_t k = 0; k < kfs.size(); ++k) {
    if (kf_fixed[k] || kfs[k]->bad) continue;
    motion[kfs[k]] = pose[k].inverse() * before[k];
    kfs[k]->set_pose(pose[k]);
  }
  for (size_t p = 0; p < pts.size(); ++p) {
    MapPoint& mp = *pts[p];
    if (mp.bad) continue;
    mp.p_world = Eigen::Vector3d(pt_x[p][0], pt_x[p][1], pt_x[p][2]);
    const SolvedPoint& sp = solved_pt[p];
    if (sp.exact && mp.ref_kf == sp.ref && mp.observations.size() == sp.n_obs) {
      mp.normal = sp.normal;
      mp.min_distance = sp.min_distance;
      mp.max_distance = sp.max_distance;
    } else {
      mp.update_normal_and_depth();  // changed meanwhile, or seen from outside the problem
    }
  }
  if (o.unlocked) {
    hold.next_slice("the global BA's write-back");
    // What was made while the solve ran follows the solved keyframe it is
    // most covisible with (or the newest solved one).
    const Pose* newest = motion.count(map.keyframe(newest_id)) ? &motion[map.keyframe(newest_id)] : nullptr;
    auto motion_of = [&](const KeyFrame* kf) -> const Pose* {
      auto it = motion.find(kf);
      if (it != motion.end()) return &it->second;
      if (index_of(kf) >= 0) return nullptr;  // fixed
      for (KeyFrame* c : kf->best_covisibles(-1)) {
        auto jt = motion.find(c);
        if (jt != motion.end()) return &jt->second;
      }
      return newest;
    };
    for (int id = last_kf_id + 1; id <= map.max_keyframe_id(); ++id) {
      KeyFrame* kf = map.keyframe(id);
      if (kf->bad || (o.map_id >= 0 && kf->map_id != o.map_id)) continue;
      if (const Pose* M = motion_of(kf)) {
        const Pose m = *M;
        kf->set_pose(kf->T_cam_world() * m.inverse());
        motion[kf] = m;
      }
    }
    auto follow = [&](MapPoint& mp) {
      if (mp.bad || !mp.ref_kf) return;
      if (o.map_id >= 0 && mp.ref_kf->map_id != o.map_id) return;
      auto it = motion.find(mp.ref_kf);
      if (it == motion.end()) return;
      mp.p_world = it->second * mp.p_world;
      mp.update_normal_and_depth();
    };
    for (const MapPointPtr& mp : followers) follow(*mp);
    for (auto it = map.points().lower_bound(first_new_point_id); it != map.points().end(); ++it) follow(*it->second);
  }
  const size_t n_in = obs.size() - st.outliers;
  st.mean_chi2_after = n_in ? after / n_in : 0;
  hold.unlock(o.unlocked ? "the global BA's follow-up" : "the global BA's write-back");
  resume();
  st.longest_lock_ms = hold.longest_slice_ms();
  st.longest_lock_slice = hold.longest_slice();
  st.longest_lock_cpu_ms = hold.longest_slice_cpu_ms();
  return st;
}

namespace {
// Residual of one pose-graph edge; parameters [t(3)], [q(4) x y z w] per node.
struct PoseGraphCost {
  PoseGraphCost(const Pose& T_ij, double w) : w(w) {
    t_ij = T_ij.translation();
    q_ij = Eigen::Quaterniond(T_ij.linear()).normalized();
  }
  template <typename T>
  bool operator()(const T* ti, const T* qi, const T* tj, const T* qj, T* r) const {
    using Q = Eigen::Quaternion<T>;
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Q> Qi(qi), Qj(qj);
    const Eigen::Map<const V> Ti(ti), Tj(tj);
    // T_ci_cj = T_i * T_j^-1: R = Ri Rj^T, t = ti - R tj.
    const Q Rij = Qi * Qj.conjugate();
    const V tij = Ti - Rij * Tj;
    // E = T_meas^-1 * T_ci_cj.
    const Q Qm = q_ij.cast<T>().conjugate();
    const Q Re = Qm * Rij;
    const V te = Qm * (tij - t_ij.cast<T>());
    for (int k = 0; k < 3; ++k) r[k] = T(w) * te[k];
    r[3] = T(2.0 * w) * Re.x();
    r[4] = T(2.0 * w) * Re.y();
    r[5] = T(2.0 * w) * Re.z();
    if (Re.w() < T(0))
      for (int k = 3; k < 6; ++k) r[k] = -r[k];
    return true;
  }
  Eigen::Vector3d t_ij;
  Eigen::Quaterniond q_ij;
  double w;
};
}  // namespace

PoseGraphStats optimize_pose_graph(std::vector<Pose>& T, const std::vector<char>& fixed,
                                   const std::vector<PoseGraphEdge>& edges, int iterations) {
  PoseGraphStats st;
  st.nodes = static_cast<int>(T.size());
  st.edges = static_cast<int>(edges.size());
  if (T.empty() || edges.empty()) return st;
  std::vector<std::array<double, 3>> t(T.size());
  std::vector<std::array<double, 4>> q(T.size());
  for (size_t k = 0; k < T.size(); ++k) {
    const Eigen::Quaterniond r(T[k].linear());
    for (int c = 0; c < 3; ++c) t[k][c] = T[k].translation()[c];
    q[k] = {r.x(), r.y(), r.z(), r.w()};
  }
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold quat;
  for (const auto& e : edges) {
    auto* cost = new ceres::AutoDiffCostFunction<PoseGraphCost, 6, 3, 4, 3, 4>(new PoseGraphCost(e.T_i_j, e.weight));
    problem.AddResidualBlock(cost, nullptr, t[e.i].data(), q[e.i].data(), t[e.j].data(), q[e.j].data());
  }
  for (size_t k = 0; k < T.size(); ++k) {
    if (!problem.HasParameterBlock(t[k].data())) continue;
    problem.SetManifold(q[k].data(), &quat);
    if (fixed[k]) {
      problem.SetParameterBlockConstant(t[k].data());
      problem.SetParameterBlockConstant(q[k].data());
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  Stopwatch sw;
  ceres::Solve(so, &problem, &sum);
  st.solve_ms = sw.elapsed_ms();
  st.iterations = static_cast<int>(sum.iterations.size());
  st.initial_cost = sum.initial_cost;
  st.final_cost = sum.final_cost;
  for (size_t k = 0; k < T.size(); ++k) {
    if (fixed[k]) continue;
    Eigen::Quaterniond r(q[k][3], q[k][0], q[k][1], q[k][2]);
    r.normalize();
    T[k].linear() = r.toRotationMatrix();
    T[k].translation() = Eigen::Vector3d(t[k][0], t[k][1], t[k][2]);
  }
  return st;
}

}  // namespace seamesh::tracking

// `seamesh eval ate` and `seamesh eval rpe`: trajectory evaluation with evo's rules.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/trajectory_io.h"

namespace seamesh::cli {
namespace {

nlohmann::json stats_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"sse", s.sse},       {"count", s.count}};
}

void print_stats(const std::string& title, const ErrorStats& s) {
  std::cout << title << "\n\n";
  for (auto [name, v] : std::vector<std::pair<const char*, double>>{{"max", s.max},
                                                                   {"mean", s.mean},
                                                                   {"median", s.median},
                                                                   {"min", s.min},
                                                                   {"rmse", s.rmse},
                                                                   {"sse", s.sse},
                                                                   {"std", s.std}})
    std::cout << fmt::format("{:>10}\t{:.6f}\n", name, v);
}

struct TrajArgs {
  std::string est, ref, format = "auto", format_old, json;
  double max_dt = 0.01;
  // The trajectory format: --traj-format, or the deprecated --format (which
  // names the dataset layout in the commands that read a dataset).
  TrajectoryFormat trajectory_format() const {
    if (!format_old.empty()) {
      spdlog::warn("eval: --format is deprecated here: use --traj-format {} (--format is the dataset layout "
                   "elsewhere)", format_old);
      return parse_trajectory_format(format_old);
    }
    return parse_trajectory_format(format);
  }
};

// compute_ate / compute_rpe see poses, not files: name both files in their
// errors (no overlap in time, too few poses, degenerate alignment).
template <class F>
auto naming_files(const char* what, const TrajArgs& a, F&& f) {
  try {
    return f();
  } catch (const Error& e) {
    throw Error(fmt::format("eval {}: estimate '{}' against reference '{}': {}", what, a.est, a.ref, e.what()));
  }
}

void add_common(CLI::App* c, TrajArgs& a) {
  c->add_option("EST", a.est, "Estimated trajectory (TUM, KITTI or EuRoC CSV)")->required()->check(CLI::ExistingFile);
  c->add_option("GT", a.ref, "Reference trajectory")->required()->check(CLI::ExistingFile);
  c->add_option("--traj-format", a.format, "Trajectory format: auto, tum, kitti, euroc")->capture_default_str();
  c->add_option("--format", a.format_old, "Deprecated: --traj-format");
  c->add_option("--max-dt", a.max_dt, "Maximum stamp difference for association, s")->capture_default_str();
  c->add_option("--json", a.json, "Also write the figures to this JSON file");
}

const Registrar kRegistrar(20, [](CLI::App& app) {
  CLI::App* eval = eval_subcommand(app);

  auto ate_args = std::make_shared<TrajArgs>();
  auto align = std::make_shared<std::string>("se3");
  auto save_aligned = std::make_shared<std::string>();
  CLI::App* ate = eval->add_subcommand("ate", "Absolute trajectory error (evo_ape, translation part)");
  add_common(ate, *ate_args);
  ate->add_option("--align", *align, "Alignment: se3, sim3 or none")->capture_default_str();
  ate->add_option("--save-aligned", *save_aligned, "Write the aligned estimate (TUM) here");
  ate->callback([ate_args, align, save_aligned] {
    const auto fmt_ = ate_args->trajectory_format();
    const Trajectory est = read_trajectory(ate_args->est, fmt_);
    const Trajectory ref = read_trajectory(ate_args->ref, fmt_);
    AteOptions o;
    o.align = parse_alignment(*align);
    o.max_dt_s = ate_args->max_dt;
    o.match_by_index = detect_trajectory_format(ate_args->est) == TrajectoryFormat::kKitti;
    const AteResult r = naming_files("ate", *ate_args, [&] { return compute_ate(est, ref, o); });
    std::cout << fmt::format("compared {} poses ({} estimated, {} reference{})\n", r.matched, est.size(), ref.size(),
                             o.match_by_index ? ", matched by index" : fmt::format(", max dt {} s", o.max_dt_s));
    const char* al = o.align == Alignment::kSe3 ? "SE(3) Umeyama alignment"
                     : o.align == Alignment::kSim3 ? "Sim(3) Umeyama alignment" : "no alignment";
    std::cout << fmt::format("scale {:.6f}\n", r.alignment.s);
    print_stats(fmt::format("APE w.r.t. translation part (m)\n(with {})", al), r.stats);
    if (!ate_args->json.empty()) {
      nlohmann::json j = stats_json(r.stats);
      j["matched"] = r.matched;
      j["scale"] = r.alignment.s;
      j["align"] = *align;
      j["est"] = ate_args->est;
      j["ref"] = ate_args->ref;
      write_file_atomic(ate_args->json, j.dump(2) + "\n");
    }
    if (!save_aligned->empty()) write_tum(*save_aligned, apply_similarity(est, r.alignment));
  });

  auto rpe_args = std::make_shared<TrajArgs>();
  auto rpe_opts = std::make_shared<RpeOptions>();
  CLI::App* rpe = eval->add_subcommand("rpe", "Relative pose error (evo_rpe), translation and rotation");
  add_common(rpe, *rpe_args);
  rpe->add_option("--delta", rpe_opts->delta, "Delta between poses of a pair")->capture_default_str();
  rpe->add_option("--delta-unit", rpe_opts->delta_unit, "frames or m")->capture_default_str();
  rpe->add_flag("--all-pairs", rpe_opts->all_pairs, "Use every pair delta apart");
  rpe->callback([rpe_args, rpe_opts] {
    const auto fmt_ = rpe_args->trajectory_format();
    const Trajectory est = read_trajectory(rpe_args->est, fmt_);
    const Trajectory ref = read_trajectory(rpe_args->ref, fmt_);
    RpeOptions o = *rpe_opts;
    o.max_dt_s = rpe_args->max_dt;
    o.match_by_index = detect_trajectory_format(rpe_args->est) == TrajectoryFormat::kKitti;
    const RpeResult r = naming_files("rpe", *rpe_args, [&] { return compute_rpe(est, ref, o); });
    std::cout << fmt::format("compared {} pose pairs (delta {} {})\n", r.pairs, o.delta, o.delta_unit);
    print_stats("RPE w.r.t. translation part (m)", r.trans_m);
    std::cout << "\n";
    print_stats("RPE w.r.t. rotation angle (deg)", r.rot_deg);
    if (!rpe_args->json.empty()) {
      nlohmann::json j;
      j["trans_m"] = stats_json(r.trans_m);
      j["rot_deg"] = stats_json(r.rot_deg);
      j["pairs"] = r.pairs;
      write_file_atomic(rpe_args->json, j.dump(2) + "\n");
    }
  });
});

}  // namespace
}  // namespace seamesh::cli

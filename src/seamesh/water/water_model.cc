#include "seamesh/water/water_model.h"

#include <cmath>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/water/spectral_water.h"

namespace seamesh {
namespace {

struct Preset {
  const char* type;
  std::array<double, 3> transmission_rgb;  // per metre, UWCNN table
  // Veiling light RGB. Not measured: chosen from the hue of real images of
  // each water class (UIEB / U45): clear oceanic water scatters blue, coastal
  // water with chlorophyll and dissolved organic matter turns green then
  // yellow-brown, and turbid water backscatters more overall.
  std::array<double, 3> B_inf_rgb;
};

const Preset kPresets[] = {
    {"I", {0.85, 0.961, 0.982}, {0.05, 0.30, 0.50}},
    {"IA", {0.84, 0.955, 0.975}, {0.05, 0.32, 0.50}},
    {"IB", {0.83, 0.95, 0.968}, {0.06, 0.34, 0.48}},
    {"II", {0.80, 0.925, 0.94}, {0.07, 0.38, 0.45}},
    {"III", {0.75, 0.885, 0.89}, {0.08, 0.42, 0.40}},
    {"1", {0.75, 0.885, 0.875}, {0.10, 0.45, 0.38}},
    {"3", {0.71, 0.82, 0.80}, {0.12, 0.48, 0.34}},
    {"5", {0.67, 0.73, 0.67}, {0.15, 0.50, 0.30}},
    {"7", {0.62, 0.61, 0.50}, {0.20, 0.48, 0.22}},
    {"9", {0.55, 0.46, 0.29}, {0.25, 0.42, 0.15}},
};

// One table: the enum order, the names and the yaml header of each family.
struct ModelInfo {
  WaterModel model;
  const char* name;
  const char* yaml_comment;
};
const ModelInfo kModels[] = {
    {WaterModel::kJaffe, "jaffe", "Jaffe-McGlamery degradation parameters"},
    {WaterModel::kRevised, "revised", "Akkaynak-Treibitz revised model (spectral) degradation parameters"},
    {WaterModel::kUwcnn, "uwcnn", "UWCNN synthesis (homogeneous global light) degradation parameters"},
    {WaterModel::kPsf, "psf", "Blurred direct signal (range-dependent PSF, own veiling light) degradation parameters"},
};

// Throws Error for a value outside the enum (a cast from a bad integer).
const ModelInfo& model_info(WaterModel m) {
  for (const auto& i : kModels)
    if (i.model == m) return i;
  throw Error("water: model has an invalid value " + std::to_string(static_cast<int>(m)));
}

}  // namespace

const std::vector<std::string>& water_model_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& i : kModels) n.push_back(i.name);
    return n;
  }();
  return names;
}

std::string water_model_name(WaterModel m) { return model_info(m).name; }

WaterModel water_model_from_name(const std::string& name) {
  for (const auto& i : kModels)
    if (name == i.name) return i.model;
  std::string list;
  for (const auto& n : water_model_names()) list += (list.empty() ? "" : ", ") + n;
  throw Error("unknown water model '" + name + "'; valid models: " + list);
}

void WaterParams::check() const {
  model_info(model);
  for (int c = 0; c < 3; ++c) {
    if (!(beta[c] >= 0) || !std::isfinite(beta[c])) throw Error("water: beta[" + std::to_string(c) + "] must be >= 0");
    if (!(B_inf[c] >= 0 && B_inf[c] <= 1)) throw Error("water: B_inf[" + std::to_string(c) + "] must be in [0,1]");
  }
  if (!(global_light >= 0 && global_light <= 1)) throw Error("water: global_light must be in [0,1]");
  if (!(G >= 0) || !std::isfinite(G)) throw Error("water: G must be >= 0");
  if (!(psf_sigma_px_per_m >= 0 && psf_sigma_px_per_m <= 20)) throw Error("water: psf_sigma_px_per_m must be in [0,20]");
  if (!(shot_dn2_per_dn >= 0) || !(read_sigma_dn >= 0)) throw Error("water: noise parameters must be >= 0");
  if (!(range_scale > 0 && range_scale <= 100)) throw Error("water: range_scale must be in (0,100]");
  if (!(fallback_depth_m > 0)) throw Error("water: fallback_depth_m must be > 0");
  if (!(psf_angle_rad >= 0 && psf_angle_rad <= 0.1)) throw Error("water: psf_angle_rad must be in [0,0.1]");
  if (!(ambient_depth_m >= 0 && ambient_depth_m <= 100)) throw Error("water: ambient_depth_m must be in [0,100]");
  const bool derived = veil[0] < 0 && veil[1] < 0 && veil[2] < 0;
  for (int c = 0; c < 3; ++c) {
    if (!(scatter_albedo[c] >= 0 && scatter_albedo[c] <= 1))
      throw Error("water: scatter_albedo[" + std::to_string(c) + "] must be in [0,1]");
    if (!derived && !(veil[c] >= 0 && veil[c] <= 1))
      throw Error("water: veil[" + std::to_string(c) + "] must be in [0,1] (or all negative: derived)");
  }
  if (light.enabled && !(light.reference_m > 0)) throw Error("water: light.reference_m must be > 0");
}

std::array<double, 3> veiling_light(const WaterParams& p) {
  switch (p.model) {
    case WaterModel::kUwcnn: return {p.global_light, p.global_light, p.global_light};
    case WaterModel::kPsf: {
      if (p.veil[0] >= 0 || p.veil[1] >= 0 || p.veil[2] >= 0) return p.veil;
      std::array<double, 3> v{};
      for (int c = 0; c < 3; ++c) v[c] = p.scatter_albedo[c] * std::exp(-p.beta[c] * p.ambient_depth_m);
      return v;
    }
    case WaterModel::kJaffe:
    case WaterModel::kRevised: break;
  }
  return p.B_inf;
}

const std::vector<std::string>& jerlov_types() {
  static const std::vector<std::string> types = [] {
    std::vector<std::string> t;
    for (const auto& p : kPresets) t.push_back(p.type);
    return t;
  }();
  return types;
}

WaterParams water_preset(const std::string& jerlov_type) {
  for (const auto& p : kPresets) {
    if (jerlov_type != p.type) continue;
    WaterParams w;
    w.name = std::string("jerlov_") + p.type;
    for (int c = 0; c < 3; ++c) {
      w.beta[c] = -std::log(p.transmission_rgb[c]);
      w.B_inf[c] = p.B_inf_rgb[c];
    }
    // McGlamery's G is empirical and below the attenuation; half of the
    // smallest beta keeps the forward-scatter weight positive in every channel.
    w.G = 0.5 * std::min({w.beta[0], w.beta[1], w.beta[2]});
    // Turbid water blurs more: PSF growth rises with the mean attenuation.
    w.psf_sigma_px_per_m = 0.1 + 0.4 * (w.beta[0] + w.beta[1] + w.beta[2]) / 3.0;
    return w;
  }
  std::string list;
  for (const auto& t : jerlov_types()) list += (list.empty() ? "" : ", ") + t;
  throw Error("unknown Jerlov water type '" + jerlov_type + "'; valid types: " + list);
}

std::string water_params_yaml(const WaterParams& p, const std::vector<std::string>& extra) {
  std::ostringstream o;
  o.precision(9);
  auto v3 = [&](const char* key, const std::array<double, 3>& v) {
    o << key << ": [" << v[0] << ", " << v[1] << ", " << v[2] << "]\n";
  };
  o << "%YAML:1.0\n---\n";
  const ModelInfo& info = model_info(p.model);
  o << "# " << info.yaml_comment << " (seamesh water_model.h). Channel order R, G, B.\n";
  o << "Water.name: \"" << p.name << "\"\n";
  o << "Water.model: \"" << info.name << "\"\n";
  v3("Water.beta_per_m", p.beta);
  std::array<double, 3> tr{std::exp(-p.beta[0]), std::exp(-p.beta[1]), std::exp(-p.beta[2])};
  v3("Water.transmission_per_m", tr);
  v3("Water.B_inf", p.B_inf);
  if (p.model == WaterModel::kUwcnn) o << "Water.global_light: " << p.global_light << "\n";
  if (p.model == WaterModel::kRevised) v3("Water.beta_B_per_m", spectral::backscatter_beta(p.beta));
  if (p.model == WaterModel::kPsf) {
    o << "Water.psf.angle_rad: " << p.psf_angle_rad << "\n";
    v3("Water.psf.scatter_albedo", p.scatter_albedo);
    o << "Water.psf.ambient_depth_m: " << p.ambient_depth_m << "\n";
    v3("Water.psf.veil", veiling_light(p));
    o << "# psf reads neither Water.B_inf nor Water.G_per_m nor Water.psf_sigma_px_per_m.\n";
  }
  o << "Water.G_per_m: " << p.G << "\n";
  o << "Water.psf_sigma_px_per_m: " << p.psf_sigma_px_per_m << "\n";
  o << "Water.shot_dn2_per_dn: " << p.shot_dn2_per_dn << "\n";
  o << "Water.read_sigma_dn: " << p.read_sigma_dn << "\n";
  o << "Water.range_scale: " << p.range_scale << "\n";
  o << "Water.fallback_depth_m: " << p.fallback_depth_m << "\n";
  o << "Water.invalid_depth_rule: \"push-pull fill from valid neighbours\"\n";
  o << "Water.light.enabled: " << (p.light.enabled ? 1 : 0) << "\n";
  v3("Water.light.offset_m", p.light.offset_m);
  o << "Water.light.reference_m: " << p.light.reference_m << "\n";
  o << "Water.light.fx: " << p.light.fx << "\nWater.light.fy: " << p.light.fy << "\n";
  o << "Water.light.cx: " << p.light.cx << "\nWater.light.cy: " << p.light.cy << "\n";
  for (const auto& e : extra) o << e << "\n";
  return o.str();
}

void write_water_yaml(const std::string& path, const WaterParams& p, const std::vector<std::string>& extra) {
  write_file_atomic(path, water_params_yaml(p, extra));
}

}  // namespace seamesh

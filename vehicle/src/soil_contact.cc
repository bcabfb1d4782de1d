#include "selene/vehicle/soil_contact.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"

namespace selene::vehicle {
namespace {

constexpr int kMaxPoints = 16;
// The braking kinematic ratio v / (r w) = 1 / (1 + i) grows without bound
// as the wheel locks; past this the shear is saturated anyway.
constexpr double kMaxSpeedRatio = 50;

// Gauss-Legendre nodes and weights on [-1, 1] for 1..kMaxPoints points,
// by Newton's method on P_n (Abramowitz and Stegun 25.4.29).
struct GaussTable {
  double x[kMaxPoints + 1][kMaxPoints]{}, w[kMaxPoints + 1][kMaxPoints]{};
  GaussTable() {
    for (int n = 1; n <= kMaxPoints; ++n) {
      for (int k = 0; k < n; ++k) {
        double t = std::cos(std::numbers::pi * (k + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; ++it) {
          double p0 = 1, p1 = t;
          for (int m = 2; m <= n; ++m) {
            const double p2 = ((2 * m - 1) * t * p1 - (m - 1) * p0) / m;
            p0 = p1;
            p1 = p2;
          }
          if (n == 1) p0 = 1;
          dp = n * (t * p1 - p0) / (t * t - 1);
          const double step = p1 / dp;
          t -= step;
          if (std::abs(step) < 1e-16) break;
        }
        x[n][k] = t;
        w[n][k] = 2 / ((1 - t * t) * dp * dp);
      }
    }
  }
};

const GaussTable& Gauss() {
  static const GaussTable table;
  return table;
}

}  // namespace

void ValidateSoil(const terrain::SoilClass& soil, double width, const SoilModelParams& p) {
  SELENE_THROW_UNLESS(width > 0, "wheel width {} m must be > 0", width);
  SELENE_THROW_UNLESS(soil.k_c / width + soil.k_phi > 0,
                      "soil '{}' cannot carry a wheel {} m wide: k_c / b + k_phi = {} N/m^(n+2) is not positive",
                      soil.name, width, soil.k_c / width + soil.k_phi);
  SELENE_THROW_UNLESS(soil.n > 0 && soil.shear_modulus > 0, "soil '{}': n and K must be positive", soil.name);
  SELENE_THROW_UNLESS(p.c1 >= 0 && p.c2 >= 0 && p.c1 + p.c2 <= 0.95,
                      "soil model: c1 = {}, c2 = {} must be >= 0 with c1 + c2 <= 0.95", p.c1, p.c2);
  SELENE_THROW_UNLESS(p.quadrature_points >= 2 && p.quadrature_points <= kMaxPoints,
                      "soil model: quadrature_points {} must lie in [2, {}]", p.quadrature_points, kMaxPoints);
  SELENE_THROW_UNLESS(p.lateral_shear_modulus_ratio > 0, "soil model: lateral_shear_modulus_ratio must be > 0");
  SELENE_THROW_UNLESS(p.grouser_height_m >= 0 && p.hunt_crossley_alpha_s_m >= 0 && p.unloading_stiffness_ratio >= 1 &&
                          p.low_speed_damping_s_m >= 0 && p.low_speed_m_s > 0,
                      "soil model: grouser height, Hunt-Crossley alpha and damping must be >= 0, the unloading "
                      "stiffness ratio >= 1 and the low speed > 0");
  SELENE_THROW_UNLESS(p.slip_sinkage_n1 >= 0 && p.slip_sinkage_n1 <= 2,
                      "soil model: slip_sinkage_n1 {} must lie in [0, 2]", p.slip_sinkage_n1);
  if (p.bulldozing) {
    SELENE_THROW_UNLESS(p.gravity_m_s2 > 0, "soil model: gravity_m_s2 {} must be > 0 for bulldozing", p.gravity_m_s2);
    SELENE_THROW_UNLESS(soil.friction_angle > 0 && soil.friction_angle < 0.5 * std::numbers::pi && soil.density >= 0,
                        "soil '{}': bulldozing needs a friction angle in (0, 90) deg and a density >= 0", soil.name);
  }
}

double BulldozingResistance(const terrain::SoilClass& soil, double b, double z, double g) {
  if (z <= 0) return 0;
  const double phi = soil.friction_angle, tan_phi = std::tan(phi), cos2 = std::cos(phi) * std::cos(phi);
  const double t = std::tan(0.25 * std::numbers::pi + 0.5 * phi);
  const double n_q = std::exp(std::numbers::pi * tan_phi) * t * t;
  const double n_c = (n_q - 1) / tan_phi, n_gamma = 2 * (n_q + 1) * tan_phi;
  const double k_pc = (n_c - tan_phi) * cos2, k_pgamma = (2 * n_gamma / tan_phi + 1) * cos2;
  return b * (0.67 * soil.cohesion * z * k_pc + 0.5 * soil.density * g * z * z * k_pgamma);
}

SoilWheelForces SoilStresses(const terrain::SoilClass& soil, const SoilModelParams& p, double r, double b,
                             const SoilWheelState& st) {
  SoilWheelForces f;
  const double z_total = std::min(st.sinkage_m, r);
  if (z_total <= 0 || st.stress_scale <= 0) return f;
  const double rho = std::clamp(st.standing, 0.0, 1.0);
  const double i = std::clamp(st.slip, -1.0, 1.0);
  // slip sinkage (Ding et al.): the exponent grows with the slip; exactly
  // the soil's n when slip_sinkage_n1 = 0
  const double n_exp = soil.n + p.slip_sinkage_n1 * std::abs(i);
  // multi-pass: soil compacted to p_u at depth z_u reloads along the stiff
  // line p_u + k_u (d - z_u), which is positive below d0; the contact
  // starts there
  const bool rut = st.rut_depth_m > 0 && st.rut_pressure_pa > 0;
  const double k_virgin = soil.k_c / b + soil.k_phi;  // sigma = k_virgin d^n on virgin soil
  const double z_u = rut ? std::min(st.rut_depth_m, r) : 0.0;
  const double k_u = rut ? p.unloading_stiffness_ratio * k_virgin * std::pow(z_u, n_exp - 1) : 0.0;
  const double p_u = rut ? st.rut_pressure_pa : 0.0;
  const double d0 = rut ? std::max(0.0, z_u - p_u / k_u) : 0.0;
  const double z = z_total - d0;
  if (z <= 0) return f;
  const double tf = std::acos(1 - z / r);
  const double tr = -rho * tf;
  const double tm = (1 - rho) * (p.c1 + p.c2 * std::abs(i)) * tf;
  f.entry_angle = tf;
  f.exit_angle = tr;
  f.max_stress_angle = tm;
  const double cos_tf = std::cos(tf), sin_tf = std::sin(tf);
  const double k = k_virgin * std::pow(r, n_exp);
  const bool linear = n_exp == 1.0;
  const double tan_phi = std::tan(soil.friction_angle);
  const double lambda = st.stress_scale;
  const double cohesion = soil.cohesion * lambda;
  const double rs = r + p.grouser_height_m;
  // v / (r w): 1 - i driving; 1 / (1 + i) braking (i = r w / v - 1)
  const double q = i >= 0 ? 1 - i : std::min(kMaxSpeedRatio, 1 / std::max(1 + i, 1 / kMaxSpeedRatio));
  const double qy = st.tan_slip_angle * (i >= 0 ? 1.0 : q);  // v_y / (r w)
  const double inv_kx = 1 / soil.shear_modulus, inv_ky = inv_kx / p.lateral_shear_modulus_ratio;
  const double sigma_scale = k * lambda;
  double sx = 0, sz = 0, tx_sin = 0, tx_cos = 0, ty = 0, tx = 0;
  const GaussTable& g = Gauss();
  const int n = p.quadrature_points;
  // The Wong-Reece map takes the rear segment's Gauss nodes onto the front
  // segment's in reverse order (the nodes are symmetric), so the rear
  // stresses are the front ones read backwards.
  double sigma_at[kMaxPoints];
  const auto node = [&](double theta, double w, double sigma, double c, double s) {
    // rolling: soil that entered at theta_f and slipped since; standing:
    // the whole patch displaced alike (symmetric, so the same seen from
    // either side)
    const double jx = (1 - rho) * ((rs - q * r) * (tf - theta) + q * r * ((tf - theta) - (sin_tf - s))) +
                      rho * (rs - q * r) * tf;
    const double jy = r * qy * (tf - theta);
    double tau_x = 0, tau_y = 0;
    if (jy == 0) {
      if (jx != 0) tau_x = std::copysign((cohesion + sigma * tan_phi) * -std::expm1(-std::abs(jx) * inv_kx), jx);
    } else {
      const double ex = jx * inv_kx, ey = jy * inv_ky;
      const double jn = std::sqrt(jx * jx + jy * jy);
      const double tau = (cohesion + sigma * tan_phi) * -std::expm1(-std::sqrt(ex * ex + ey * ey));
      tau_x = tau * jx / jn;
      tau_y = tau * jy / jn;
    }
    sx += w * sigma * s;
    sz += w * sigma * c;
    tx_cos += w * tau_x * c;
    tx_sin += w * tau_x * s;
    tx += w * tau_x;
    ty += w * tau_y;
  };
  {
    const double half = 0.5 * (tf - tm), mid = 0.5 * (tf + tm);
    for (int kq = 0; kq < n; ++kq) {
      const double theta = mid + half * g.x[n][kq];
      const double c = std::cos(theta), s = std::sin(theta);
      const double d = c - cos_tf;
      double sigma = d <= 0 ? 0.0 : sigma_scale * (linear ? d : std::pow(d, n_exp));
      if (rut) {  // the depth below the undisturbed surface is d0 + r d
        const double depth = d0 + r * std::max(d, 0.0);
        sigma = lambda * std::min(k_virgin * (linear ? depth : std::pow(depth, n_exp)), p_u + k_u * (depth - z_u));
      }
      sigma_at[kq] = sigma;
      node(theta, half * g.w[n][kq], sigma, c, s);
    }
  }
  if (tm > tr) {
    const double half = 0.5 * (tm - tr), mid = 0.5 * (tm + tr);
    for (int kq = 0; kq < n; ++kq) {
      const double theta = mid + half * g.x[n][kq];
      node(theta, half * g.w[n][kq], sigma_at[n - 1 - kq], std::cos(theta), std::sin(theta));
    }
  }
  {  // the largest normal stress: at theta_m, where the front law peaks
    const double dm = std::cos(tm) - cos_tf;
    const double depth = d0 + r * dm;
    f.max_pressure = rut ? lambda * std::min(k_virgin * std::pow(depth, n_exp), p_u + k_u * (depth - z_u))
                         : sigma_scale * std::pow(dm, n_exp);
  }
  if (p.bulldozing && rho < 1 && st.bulldozing_scale > 0) {
    f.bulldozing = (1 - rho) * std::min(st.bulldozing_scale, 1.0) * lambda *
                   BulldozingResistance(soil, b, z, p.gravity_m_s2);
  }
  f.drawbar_pull = b * (rs * tx_cos - r * sx) - f.bulldozing;
  f.vertical = b * (r * sz + rs * tx_sin);
  f.lateral = -b * rs * ty;
  f.torque = b * rs * rs * tx;
  return f;
}

double SoilSinkageForLoad(const terrain::SoilClass& soil, const SoilModelParams& p, double r, double b, double load,
                          double slip, double standing) {
  ValidateSoil(soil, b, p);
  SELENE_THROW_UNLESS(load > 0, "load {} N must be > 0", load);
  SoilWheelState st;
  st.slip = slip;
  st.standing = standing;
  const auto vertical = [&](double z) {
    st.sinkage_m = z;
    return SoilStresses(soil, p, r, b, st).vertical;
  };
  SELENE_THROW_UNLESS(vertical(r) >= load, "soil '{}' cannot carry {} N on this wheel within its radius", soil.name,
                      load);
  double lo = 0, hi = r;
  for (int it = 0; it < 100 && hi - lo > 1e-12 * r; ++it) {
    const double mid = 0.5 * (lo + hi);
    (vertical(mid) < load ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::filesystem::path ReferenceSoilSets() { return DataFile("terrain_cache/soils/reference_sets.json"); }

SoilFn MapSoil(const terrain::SoilMap* map) {
  return [map](double x, double y) { return &map->At(x, y); };
}

SoilWheelContact::SoilWheelContact(GroundFn ground, SoilFn soil, const SoilModelParams& params,
                                   terrain::DeformationLayer* layer)
    : ground_(std::move(ground)), soil_(std::move(soil)), p_(params), layer_(layer) {
  SELENE_THROW_UNLESS(ground_ != nullptr && soil_ != nullptr, "a soil contact needs a ground and a soil");
}

void SoilWheelContact::Compute(const WheelContactInput& in, WheelContactOutput* out) {
  *out = {};
  double zg = 0;
  Eigen::Vector3d n(0, 0, 1);
  if (!ground_(in.center.x(), in.center.y(), &zg, &n)) {  // no data: no contact, never made up
    slip_x_ = slip_y_ = 0;
    return;
  }
  const terrain::SoilClass* soil = soil_(in.center.x(), in.center.y());
  SELENE_THROW_UNLESS(soil != nullptr, "no soil at ({}, {})", in.center.x(), in.center.y());
  if (soil != validated_ || in.width != validated_width_) {
    ValidateSoil(*soil, in.width, p_);
    validated_ = soil;
    validated_width_ = in.width;
  }
  const double r = in.radius, dt = in.dt;
  Eigen::Vector3d down = -(n - n.dot(in.axle) * in.axle);
  if (down.norm() < 1e-9) return;  // wheel lying flat
  down.normalize();
  const Eigen::Vector3d rim = in.center + r * down;
  const double z = -(rim - Eigen::Vector3d(in.center.x(), in.center.y(), zg)).dot(n);  // sinkage
  Eigen::Vector3d fwd = in.axle.cross(n);
  fwd.normalize();
  const Eigen::Vector3d lat = n.cross(fwd);
  const double vx = in.linear_velocity.dot(fwd), vy = in.linear_velocity.dot(lat);
  const double vn = in.linear_velocity.dot(n);
  const double roll = r * in.angular_velocity.dot(in.axle);  // r w: + rolls forward
  const double vslip = vx - roll;
  const double vref = std::max(std::abs(vx), std::abs(roll));

  // how far the wheel has rolled out of where it was pressed in, in half
  // contact lengths: 0 standing (symmetric contact), +-1 rolling forward /
  // backward with its front in virgin soil. Motion back and forth within
  // the rut changes it continuously; only motion past +-1 meets fresh soil.
  const double geometric_z = std::max(z, z_plastic_);
  const double theta_f = geometric_z > 0 ? std::acos(1 - std::min(geometric_z, r) / r) : 0.0;
  const double half_length = std::max(r * std::sin(theta_f), 1e-3);
  const double standing = 1 - std::abs(rolled_);
  const double contact_length = half_length * (1 + standing);
  const double direction = rolled_ >= 0 ? 1.0 : -1.0;

  // plastic sinkage: loading follows the virgin curve, below z_p the soil
  // unloads along a stiff line
  double stress_scale = 1;
  double z_eff = z;
  if (z < z_plastic_) {
    z_eff = z_plastic_;
    const double ratio = p_.unloading_stiffness_ratio * (validated_->n + 0.5);
    stress_scale = std::max(0.0, 1 - ratio * (z_plastic_ - z) / z_plastic_);
  }
  const bool touching = z_eff > 0 && stress_scale > 0;

  // relaxed slip states (exact exponential update of ds/dt = (v - V s) / L)
  if (touching) {
    const double a = vref * dt / contact_length;
    const double decay = std::exp(-a);
    const double gain = a > 1e-12 ? -std::expm1(-a) / vref : dt / contact_length;
    slip_x_ = std::clamp(slip_x_ * decay + vslip * gain, -1.0, 1.0);
    slip_y_ = std::clamp(slip_y_ * decay + vy * gain, -1.0, 1.0);
  } else {
    slip_x_ = slip_y_ = 0;
  }

  SoilWheelForces f;
  if (touching) {
    SoilWheelState st;
    st.sinkage_m = z_eff;
    st.slip = std::clamp(-direction * slip_x_, -1.0, 1.0);
    st.tan_slip_angle = slip_y_;
    st.standing = standing;
    // Hunt-Crossley on the rate of sinkage
    st.stress_scale = stress_scale * std::max(0.0, 1 - p_.hunt_crossley_alpha_s_m * vn);
    st.bulldozing_scale = std::clamp(direction * vx / p_.low_speed_m_s, 0.0, 1.0);
    if (layer_ != nullptr) {
      // the rut where the soil enters the contact (never the cell under the
      // wheel's own bottom, which it writes)
      const double ahead = std::max(r * std::sin(theta_f), 1.5 * layer_->params().cell_m);
      const Eigen::Vector3d entry = rim + direction * ahead * fwd;
      const terrain::SoilDeformation d = layer_->At(entry.x(), entry.y());
      st.rut_depth_m = d.rut_depth_m;
      st.rut_pressure_pa = d.max_pressure_pa;
    }
    f = SoilStresses(*validated_, p_, r, in.width, st);
    out->slip = st.slip;
  }

  // states, once per tick: the wheel moves onto fresh soil (after one
  // contact length past its rut all of it is virgin, its surface the
  // undisturbed one)
  const double rolled = rolled_ + vx * dt / half_length;
  rolled_ = std::clamp(rolled, -1.0, 1.0);
  const double fresh = std::abs(rolled - rolled_) * half_length;
  z_plastic_ = std::max({z_plastic_ * (1 - std::min(1.0, fresh / contact_length)), z, 0.0});
  if (z_plastic_ <= 0 && z <= 0) rolled_ = 0;  // lifted clear: it lands pressed in again

  if (!touching || f.vertical <= 0) return;
  if (layer_ != nullptr && z > 0) {  // the rut this wheel leaves, across its width
    const Eigen::Vector3d half = 0.5 * in.width * in.axle;
    layer_->PressLine(rim.x() - half.x(), rim.y() - half.y(), rim.x() + half.x(), rim.y() + half.y(), z,
                      f.max_pressure);
  }
  // the low-speed damper on the contact point's slip
  const double u2 = (vref / p_.low_speed_m_s) * (vref / p_.low_speed_m_s);
  const double fade = 1 / (1 + u2 * u2);
  double c = p_.low_speed_damping_s_m * f.vertical * fade;
  if (in.effective_mass > 0 && dt > 0) c = std::min(c, 0.5 * in.effective_mass / dt);
  const Eigen::Vector3d damping = -c * (vslip * fwd + vy * lat);

  out->in_contact = true;
  out->point = rim;
  out->force = direction * f.drawbar_pull * fwd + f.lateral * lat + f.vertical * n + damping;
  out->torque = -direction * f.torque * in.axle + (r * down).cross(f.lateral * lat + damping);
  out->normal_force = f.vertical;
  out->penetration = z_eff;
  out->slip_speed = std::hypot(vslip, vy);
  out->slip_angle = std::atan2(vy, std::abs(vx));
}

WheelContacts SoilContacts(int wheels, const GroundFn& ground, const SoilFn& soil, const SoilModelParams& params,
                           terrain::DeformationLayer* layer) {
  WheelContacts c(static_cast<size_t>(std::max(wheels, 0)));
  for (auto& w : c) w = std::make_unique<SoilWheelContact>(ground, soil, params, layer);
  return c;
}

}  // namespace selene::vehicle

#include "selene/render/photometry.h"

#include <cmath>
#include <fstream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"

namespace selene::render {

ReflectanceModel ParseReflectanceModel(const std::string& name) {
  if (name == "lambert") return ReflectanceModel::kLambert;
  if (name == "lunar_lambert") return ReflectanceModel::kLunarLambert;
  if (name == "hapke") return ReflectanceModel::kHapke;
  throw Error(fmt::format("unknown reflectance model '{}' (expected lambert, lunar_lambert or hapke)", name));
}

const char* ReflectanceModelName(ReflectanceModel m) {
  switch (m) {
    case ReflectanceModel::kLambert: return "lambert";
    case ReflectanceModel::kLunarLambert: return "lunar_lambert";
    case ReflectanceModel::kHapke: return "hapke";
  }
  return "?";
}

std::filesystem::path DefaultPhotometryFile() { return DataFile("render/data/photometry.json"); }

Photometry LoadPhotometry(const std::filesystem::path& file) {
  std::ifstream in(file);
  SELENE_THROW_UNLESS(in.good(), "{}: cannot open the photometry file", file.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not valid JSON: {}", file.string(), e.what()));
  }
  auto number = [&](const nlohmann::json& obj, const std::string& path, const char* key, double lo, double hi) {
    SELENE_THROW_UNLESS(obj.is_object() && obj.contains(key) && obj[key].is_number(), "{}: {}.{} missing or not a number",
                        file.string(), path, key);
    const double v = obj[key].get<double>();
    SELENE_THROW_UNLESS(v >= lo && v <= hi, "{}: {}.{} = {} outside [{}, {}]", file.string(), path, key, v, lo, hi);
    return v;
  };
  Photometry p;
  SELENE_THROW_UNLESS(j.contains("albedo") && j.contains("hapke"), "{}: needs 'albedo' and 'hapke'", file.string());
  p.albedo = number(j["albedo"], "albedo", "value", 0.0, 1.0);
  p.hapke.w = number(j["hapke"], "hapke", "w", 0.0, 0.999);
  p.hapke.b = number(j["hapke"], "hapke", "b", -0.99, 0.99);
  p.hapke.B0 = number(j["hapke"], "hapke", "B0", 0.0, 10.0);
  p.hapke.h = number(j["hapke"], "hapke", "h", 1e-4, 2.0);
  return p;
}

double McEwenL(double g_deg) { return 1.0 - 0.019 * g_deg + 2.42e-4 * g_deg * g_deg - 1.46e-6 * g_deg * g_deg * g_deg; }

double HapkeH(double x, double w) { return (1 + 2 * x) / (1 + 2 * std::sqrt(1 - w) * x); }

double HapkeOpposition(double g_rad, const HapkeParams& p) { return p.B0 / (1 + std::tan(0.5 * g_rad) / p.h); }

double Reflectance(const Photometry& p, double cos_i, double cos_e, double g_rad) {
  if (cos_i <= 0 || cos_e <= 0) return 0.0;
  constexpr double kPi = std::numbers::pi;
  switch (p.model) {
    case ReflectanceModel::kLambert:
      return p.albedo * cos_i / kPi;
    case ReflectanceModel::kLunarLambert: {
      const double L = McEwenL(g_rad * 180 / kPi);
      return p.albedo / kPi * (2 * L * cos_i / (cos_i + cos_e) + (1 - L) * cos_i);
    }
    case ReflectanceModel::kHapke: {
      const HapkeParams& h = p.hapke;
      const double cg = std::cos(g_rad);
      const double phase = (1 - h.b * h.b) / std::pow(1 + 2 * h.b * cg + h.b * h.b, 1.5);
      return h.w / (4 * kPi) * cos_i / (cos_i + cos_e) *
             ((1 + HapkeOpposition(g_rad, h)) * phase + HapkeH(cos_i, h.w) * HapkeH(cos_e, h.w) - 1);
    }
  }
  return 0.0;
}

namespace {
Eigen::Vector3d E(const Vec3& v) { return {v[0], v[1], v[2]}; }
}  // namespace

double EarthshineFactor(const Vec3& sun_km, const Vec3& earth_km) {
  // psi at the Earth between the Sun and the Moon (the Moon at the origin)
  const Eigen::Vector3d to_sun = (E(sun_km) - E(earth_km)).normalized();
  const Eigen::Vector3d to_moon = (-E(earth_km)).normalized();
  return kFullEarthToSun * 0.5 * (1 + to_sun.dot(to_moon));
}

double EarthLitFraction(const Illumination& light) {
  const Eigen::Vector3d to_sun =
      light.earth_sun_dir.squaredNorm() > 0 ? light.earth_sun_dir.normalized() : light.sun_dir.normalized();
  // cos psi: at the Earth, between the Sun and the Moon (the site)
  return 0.5 * (1 + to_sun.dot(-light.earth_dir.normalized()));
}

Illumination SkyIllumination(int64_t tai_ns, double lat_deg, double lon_deg, double height_m) {
  const MoonEphemeris eph = ComputeMoonEphemeris(tai_ns);
  Illumination s;
  s.sun_dir = E(SiteEnuDirection(eph.sun_km, lat_deg, lon_deg, height_m)).normalized();
  s.earth_dir = E(SiteEnuDirection(eph.earth_km, lat_deg, lon_deg, height_m)).normalized();
  const double au = eph.sun_distance_km / kAuKm;
  const double full_sun = kSolarConstant / (au * au);
  s.sun_irradiance = full_sun * SunFractionNotEclipsed(SitePosition(lat_deg, lon_deg, height_m), eph.sun_km, eph.earth_km);
  s.sun_angular_radius_rad = std::asin(kSunRadiusKm / eph.sun_distance_km);
  s.earth_irradiance = full_sun * EarthshineFactor(eph.sun_km, eph.earth_km);
  // the disc: its size from the site, and the Earth-to-Sun direction as the
  // difference of the two bodies' positions in the site's axes
  const double earth_km = SiteHorizontal(eph.earth_km, lat_deg, lon_deg, height_m).distance_km;
  const double sun_km = SiteHorizontal(eph.sun_km, lat_deg, lon_deg, height_m).distance_km;
  s.earth_angular_radius_rad = std::asin(kEarthRadiusKm / earth_km);
  s.earth_sun_dir = (sun_km * s.sun_dir - earth_km * s.earth_dir).normalized();
  return s;
}

}  // namespace selene::render

// Lunar photometry: light sources (Sun, earthshine) and reflectance models,
// seed 000 section IV.B. These CPU functions are the reference the renderer's
// shaders follow term by term (the golden-scene tests compare the two).
//
// Reflectance r (1/sr) is the bidirectional reflectance: a surface lit by a
// collimated beam of irradiance E (W/m^2, on a plane normal to the beam)
// shows radiance L = r E (W/m^2/sr). Angles: i incidence, e emission, g
// phase (between the directions to the light and to the viewer).
//   Lambert:        r = rho cos i / pi
//   Lunar-Lambert:  r = (rho / pi) [2 L(g) cos i / (cos i + cos e) + (1 - L(g)) cos i],
//                   L(g) = 1 - 0.019 g + 2.42e-4 g^2 - 1.46e-6 g^3, g in degrees
//                   (McEwen 1991, Icarus 92, 298-311, the fit for the Moon)
//   Hapke:          r = (w / 4 pi) mu0 / (mu0 + mu) [(1 + B(g)) p(g) + H(mu0) H(mu) - 1],
//                   B(g) = B0 / (1 + tan(g/2) / h)      shadow-hiding opposition surge
//                   p(g) = (1 - b^2) / (1 + 2 b cos g + b^2)^1.5   Henyey-Greenstein
//                   H(x) = (1 + 2x) / (1 + 2 sqrt(1 - w) x)
//                   (Hapke 1981, JGR 86, 3039; 1986, Icarus 67, 264; without macroscopic roughness)
#pragma once

#include <filesystem>
#include <string>

#include <Eigen/Core>

#include "selene/runtime/ephemeris.h"

namespace selene::render {

enum class ReflectanceModel { kLambert = 0, kLunarLambert = 1, kHapke = 2 };

// "lambert", "lunar_lambert", "hapke"; throws selene::Error naming the others.
ReflectanceModel ParseReflectanceModel(const std::string& name);
const char* ReflectanceModelName(ReflectanceModel m);

struct HapkeParams {
  double w = 0.21, b = -0.29, B0 = 2.01, h = 0.07;
};

struct Photometry {
  ReflectanceModel model = ReflectanceModel::kHapke;
  double albedo = 0.12;  // Lambert, Lunar-Lambert
  HapkeParams hapke;
};

// Reads albedo and Hapke parameters from a JSON file (render/data/
// photometry.json is the default). Throws selene::Error naming the file and
// the bad or missing key.
Photometry LoadPhotometry(const std::filesystem::path& file);
std::filesystem::path DefaultPhotometryFile();

double McEwenL(double g_deg);
double HapkeH(double x, double w);
double HapkeOpposition(double g_rad, const HapkeParams& p);
// r (1/sr) for the given geometry; 0 when the surface faces away from the
// light or the viewer (cos_i or cos_e <= 0).
double Reflectance(const Photometry& p, double cos_i, double cos_e, double g_rad);

// The light sources of a scene, world (ENU) directions towards them.
struct Illumination {
  Eigen::Vector3d sun_dir{0, 0, 1};
  double sun_irradiance = 1361.0;  // W/m^2 normal to the beam
  double sun_angular_radius_rad = 0.004654;  // 0.2667 deg at 1 AU (half the 0.53 deg disc)
  Eigen::Vector3d earth_dir{0, 0, 1};
  double earth_irradiance = 0.0;   // W/m^2, earthshine
  // The Earth's disc in the sky (drawn behind the scene, lit on the side
  // that faces the Sun): its angular radius, asin(R_earth / distance)
  // (0.95 deg at the mean distance; 0: no disc), and the direction from the
  // Earth to the Sun (zero: sun_dir, which differs from it by the Sun's
  // parallax across the Earth-Moon distance, under 0.15 deg).
  double earth_angular_radius_rad = 0.0;
  Eigen::Vector3d earth_sun_dir{0, 0, 0};
};

// The Earth's disc seen from the Moon: a Lambert sphere of the Earth's Bond
// albedo (0.306, NASA's Earth fact sheet), lit by the Sun's irradiance.
inline constexpr double kEarthAlbedo = 0.306;
// The lit fraction of the Earth's disc seen from the Moon at phase angle
// psi (Sun-Earth-Moon): (1 + cos psi) / 2, the area of a sphere's lit
// phase over its disc's.
double EarthLitFraction(const Illumination& light);

inline constexpr double kSolarConstant = 1361.0;  // W/m^2 at 1 AU (Kopp & Lean 2011, GRL 38, L01706)
inline constexpr double kAuKm = 149597870.7;
// Full Earth seen from the Moon against the Sun: magnitudes -16.8 and
// -26.7, about 1e-4 (seed 000 section IV.B).
inline constexpr double kFullEarthToSun = 1e-4;

// Earthshine phase law (seed 000: "a simple cosine function of the
// Sun-Earth-Moon phase angle"): the Earth's lit fraction (1 + cos psi) / 2,
// psi the Sun-Earth-Moon angle, times the full-Earth ratio.
double EarthshineFactor(const Vec3& sun_km, const Vec3& earth_km);

// Sun and Earth for a site at a time: directions in the site's east, north,
// up axes, the Sun's irradiance from its distance (inverse square, eclipse
// by the Earth included), earthshine from the phase law and the Earth's
// disc (its angular radius from its distance, the Sun's direction from it). Bodies below
// the horizontal are kept (the terrain's shadows hide them).
Illumination SkyIllumination(int64_t tai_ns, double lat_deg, double lon_deg, double height_m);

}  // namespace selene::render

#include "selene/terrain/soil_map.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>

#include <nlohmann/json.hpp>

#include "gdal_support.h"
#include "selene/runtime/check.h"
#include "selene/runtime/random.h"

namespace selene::terrain {

namespace {

struct FieldSpec {
  const char* key;
  double lo, hi;
  double to_si;  // table units to SI
};
// In SoilParam order.
constexpr FieldSpec kFields[kSoilParamCount] = {
    {"n", 0.1, 3.0, 1.0},
    {"k_c_N_per_m_n1", -1e9, 1e9, 1.0},  // negative for some simulants (GRC-1, GRC-3)
    {"k_phi_N_per_m_n2", 0, 1e12, 1.0},
    {"cohesion_Pa", 0, 1e7, 1.0},
    {"friction_angle_deg", 0, 80, std::numbers::pi / 180.0},
    {"shear_modulus_m", 1e-5, 1.0, 1.0},
    {"density_kg_m3", 100, 5000, 1.0},
};

double& Param(SoilClass& s, int k) {
  double* p[kSoilParamCount] = {&s.n, &s.k_c, &s.k_phi, &s.cohesion, &s.friction_angle, &s.shear_modulus, &s.density};
  return *p[k];
}


}  // namespace

std::vector<SoilClass> LoadSoilClasses(const std::filesystem::path& path) {
  std::ifstream in(path);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: soil class table not found", path.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not valid JSON: {}", path.string(), e.what()));
  }
  SELENE_THROW_UNLESS(j.value("format", "") == "selene-soil-classes", "{}: not a Selene soil class table",
                      path.string());
  SELENE_THROW_UNLESS(j.contains("classes") && j["classes"].is_array() && !j["classes"].empty(),
                      "{}: 'classes' must be a non-empty list", path.string());
  std::vector<SoilClass> out;
  std::set<int> ids;
  std::set<std::string> names;
  for (size_t k = 0; k < j["classes"].size(); ++k) {
    const auto& c = j["classes"][k];
    SELENE_THROW_UNLESS(c.is_object(), "{}: class {}: not an object", path.string(), k);
    const auto field = [&](const char* key, double lo, double hi) {
      SELENE_THROW_UNLESS(c.contains(key) && c[key].is_number(), "{}: class {}: field '{}' is missing or not a number",
                          path.string(), k, key);
      const double v = c[key].get<double>();
      SELENE_THROW_UNLESS(v >= lo && v <= hi, "{}: class {}: '{}' = {} is out of range [{}, {}]", path.string(), k,
                          key, v, lo, hi);
      return v;
    };
    SoilClass s;
    s.id = static_cast<int>(field("id", 0, 255));
    SELENE_THROW_UNLESS(ids.insert(s.id).second, "{}: class {}: id {} is used twice", path.string(), k, s.id);
    SELENE_THROW_UNLESS(c.contains("name") && c["name"].is_string(), "{}: class {}: 'name' is missing",
                        path.string(), k);
    s.name = c["name"].get<std::string>();
    SELENE_THROW_UNLESS(names.insert(s.name).second, "{}: class {}: name '{}' is used twice", path.string(), k,
                        s.name);
    for (int f = 0; f < kSoilParamCount; ++f) Param(s, f) = field(kFields[f].key, kFields[f].lo, kFields[f].hi) * kFields[f].to_si;
    s.source = c.value("source", "");
    if (c.contains("spread")) {
      const auto& sp = c["spread"];
      SELENE_THROW_UNLESS(sp.is_object(), "{}: class {}: 'spread' must be an object", path.string(), k);
      for (const auto& [key, value] : sp.items()) {
        int f = 0;
        while (f < kSoilParamCount && key != kFields[f].key) ++f;
        SELENE_THROW_UNLESS(f < kSoilParamCount, "{}: class {}: spread of '{}': no such field", path.string(), k, key);
        SELENE_THROW_UNLESS(value.is_object() && value.size() == 1,
                            "{}: class {}: spread of '{}' must be one of {{\"normal\": sd}}, {{\"lognormal\": cv}}, "
                            "{{\"uniform\": half_width}}",
                            path.string(), k, key);
        const std::string kind = value.begin().key();
        SELENE_THROW_UNLESS(value.begin()->is_number() && value.begin()->get<double>() >= 0,
                            "{}: class {}: spread of '{}': '{}' needs a number >= 0", path.string(), k, key, kind);
        SoilSpread& d = s.spread[f];
        d.width = value.begin()->get<double>();
        if (kind == "normal") {
          d.kind = SoilSpread::Kind::kNormal;
          d.width *= kFields[f].to_si;
        } else if (kind == "uniform") {
          d.kind = SoilSpread::Kind::kUniform;
          d.width *= kFields[f].to_si;
        } else if (kind == "lognormal") {
          d.kind = SoilSpread::Kind::kLognormal;
          SELENE_THROW_UNLESS(d.width <= 2, "{}: class {}: spread of '{}': a coefficient of variation of {} is too wide",
                              path.string(), k, key, d.width);
        } else {
          throw Error(fmt::format("{}: class {}: spread of '{}': unknown distribution '{}' (normal, lognormal, uniform)",
                                  path.string(), k, key, kind));
        }
      }
    }
    out.push_back(std::move(s));
  }
  return out;
}

const SoilClass& FindSoilClass(const std::vector<SoilClass>& classes, const std::string& name) {
  std::string known;
  for (const auto& c : classes) {
    if (c.name == name) return c;
    known += (known.empty() ? "" : ", ") + c.name;
  }
  throw Error(fmt::format("no soil class '{}' (there are: {})", name, known));
}

SoilClass PerturbSoilClass(const SoilClass& soil, uint64_t seed) {
  SoilClass s = soil;
  Random rng(SplitMix64Finaliser(seed ^ SplitMix64Finaliser(0x5011ULL + static_cast<uint64_t>(soil.id))));
  for (int f = 0; f < kSoilParamCount; ++f) {
    const SoilSpread& d = soil.spread[f];
    if (d.kind == SoilSpread::Kind::kNone || d.width == 0) continue;
    double& v = Param(s, f);
    switch (d.kind) {
      case SoilSpread::Kind::kNormal: v += d.width * rng.Normal(); break;
      case SoilSpread::Kind::kUniform: v += d.width * (2 * rng.Uniform() - 1); break;
      case SoilSpread::Kind::kLognormal: {
        // median v, coefficient of variation cv: sigma^2 = ln(1 + cv^2)
        const double sigma = std::sqrt(std::log1p(d.width * d.width));
        v *= std::exp(sigma * rng.Normal());
        break;
      }
      case SoilSpread::Kind::kNone: break;
    }
    v = std::clamp(v, kFields[f].lo * kFields[f].to_si, kFields[f].hi * kFields[f].to_si);
  }
  return s;
}

SoilMap::SoilMap(const GridGeometry& geometry, std::vector<SoilClass> classes, std::vector<uint8_t> ids)
    : geometry_(geometry), classes_(std::move(classes)), ids_(std::move(ids)), index_of_id_(256, -1) {
  SELENE_THROW_UNLESS(!classes_.empty(), "a soil map needs at least one class");
  SELENE_THROW_UNLESS(ids_.size() == static_cast<size_t>(geometry.width) * geometry.height,
                      "soil map: {} ids for {}x{} cells", ids_.size(), geometry.width, geometry.height);
  for (size_t k = 0; k < classes_.size(); ++k) index_of_id_[classes_[k].id] = static_cast<int16_t>(k);
  for (size_t k = 0; k < ids_.size(); ++k) {
    SELENE_THROW_UNLESS(index_of_id_[ids_[k]] >= 0, "soil map: cell {} names class id {}, which the table lacks", k,
                        ids_[k]);
  }
}

SoilMap SoilMap::Uniform(const SoilClass& soil) {
  GridGeometry g;
  g.width = g.height = 1;
  return SoilMap(g, {soil}, {static_cast<uint8_t>(soil.id)});
}

SoilMap SoilMap::Perturbed(uint64_t seed) const {
  std::vector<SoilClass> classes;
  for (const auto& c : classes_) classes.push_back(PerturbSoilClass(c, seed));
  return SoilMap(geometry_, std::move(classes), ids_);
}

const SoilClass& SoilMap::At(double x, double y) const {
  const long i = std::lround(geometry_.I(x)), j = std::lround(geometry_.J(y));
  if (geometry_.width == 1 && geometry_.height == 1) return classes_[index_of_id_[ids_[0]]];
  if (i < 0 || j < 0 || i >= geometry_.width || j >= geometry_.height) return classes_.front();
  return classes_[index_of_id_[ids_[static_cast<size_t>(j) * geometry_.width + i]]];
}

SoilMap LoadSoilMap(const std::filesystem::path& raster, std::vector<SoilClass> classes) {
  EnsureGdal();
  const std::string p = raster.string();
  SELENE_THROW_UNLESS(std::filesystem::exists(raster), "{}: soil map not found", p);
  GdalErrors errors;
  GdalDataset ds(GDALDataset::FromHandle(GDALOpenEx(p.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr,
                                                    nullptr)));
  SELENE_THROW_UNLESS(ds != nullptr, "{}: not a raster GDAL can read: {}", p, errors.Last());
  double gt[6];
  SELENE_THROW_UNLESS(ds->GetGeoTransform(gt) == CE_None && gt[2] == 0 && gt[4] == 0,
                      "{}: the soil map needs a north-up geotransform", p);
  const int w = ds->GetRasterXSize(), h = ds->GetRasterYSize();
  std::vector<uint8_t> raw(static_cast<size_t>(w) * h);
  SELENE_THROW_UNLESS(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, w, h, raw.data(), w, h, GDT_Byte, 0, 0) == CE_None,
                      "{}: cannot read the class ids: {}", p, errors.Last());
  GridGeometry g;
  g.width = w;
  g.height = h;
  g.spacing_x = std::abs(gt[1]);
  g.spacing_y = std::abs(gt[5]);
  g.origin_x = gt[1] > 0 ? gt[0] + 0.5 * gt[1] : gt[0] + (w - 0.5) * gt[1];
  g.origin_y = gt[5] < 0 ? gt[3] + (h - 0.5) * gt[5] : gt[3] + 0.5 * gt[5];
  std::vector<uint8_t> ids(raw.size());
  std::set<int> known;
  for (const auto& c : classes) known.insert(c.id);
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const uint8_t id = raw[static_cast<size_t>(row) * w + col];
      SELENE_THROW_UNLESS(known.count(id), "{}: pixel (col {}, row {}) holds class id {}, which the table lacks", p,
                          col, row, id);
      const int i = gt[1] > 0 ? col : w - 1 - col, j = gt[5] < 0 ? h - 1 - row : row;
      ids[static_cast<size_t>(j) * w + i] = id;
    }
  }
  return SoilMap(g, std::move(classes), std::move(ids));
}

}  // namespace selene::terrain

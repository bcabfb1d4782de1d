#include "report/assets_report.h"

#include <string>

#include <fmt/format.h>

#include "report/json_file.h"

namespace selene::report {
namespace {

std::string AssetsClock(double s) {
  const auto t = static_cast<long>(s);
  return fmt::format("{}:{:02d}:{:02d}", t / 3600, t / 60 % 60, t % 60);
}

double AssetsNumber(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

}  // namespace

void WriteAssetsReport(const std::filesystem::path& md, const nlohmann::json& r, const PlotList& plots) {
  std::string s = fmt::format("# {}\n\n", r.value("scenario", std::string("run")));
  s += fmt::format("{} rovers, {:.1f} s simulated in {:.2f} s ({} mode, x{:.1f}), {} deadline misses.\n\n",
                   r.value("rovers", 0), AssetsNumber(r, "sim_time_s"), AssetsNumber(r, "wall_time_s"),
                   r.value("mode", std::string()), AssetsNumber(r, "real_time_factor"),
                   r.value("deadline_misses", 0));
  s += "## Assets\n\n| asset | type | drive | start (m) | distance (m) | end |\n|---|---|---|---|---|---|\n";
  for (const nlohmann::json& a : r["assets"]) {
    s += fmt::format("| {} | {} | {} | {:.1f}, {:.1f} | {} | {} |\n", a.value("name", std::string()),
                     a.value("type", std::string()), a.value("drive", std::string("-")), AssetsNumber(a, "x_m"),
                     AssetsNumber(a, "y_m"),
                     a.contains("distance_m") ? fmt::format("{:.1f}", AssetsNumber(a, "distance_m")) : "-",
                     a.contains("final_position_m")
                         ? fmt::format("{:.1f}, {:.1f}", a["final_position_m"][0].get<double>(),
                                       a["final_position_m"][1].get<double>())
                         : "-");
  }
  const nlohmann::json& lb = r["link_budget"];
  s += fmt::format("\n## Links to the base\n\nEach rover's path to the base ({}) once every {:g} s: direct, or "
                   "relayed through other rovers and masts when terrain blocks the line, with the fewest hops "
                   "and, among those, the largest worst-hop margin. Budget: {}; {:g} GHz, {:g} dBm, {:g} dBi at "
                   "each end, {:g} dB losses, {:g} dBm sensitivity.\n\n",
                   r["base"].value("name", std::string("base")), AssetsNumber(lb, "sample_period_s"),
                   lb.value("formula", std::string()), AssetsNumber(lb, "frequency_hz") / 1e9,
                   AssetsNumber(lb, "tx_power_dbm"), AssetsNumber(lb, "antenna_gain_dbi"),
                   AssetsNumber(lb, "system_loss_db"), AssetsNumber(lb, "rx_sensitivity_dbm"));
  s += "| rover | direct (s) | relayed (s) | no link (s) | through | worst margin (dB) |\n|---|---|---|---|---|---|\n";
  for (const nlohmann::json& a : r["assets"]) {
    if (!a.contains("link")) continue;
    const nlohmann::json& l = a["link"];
    std::string via;
    for (const auto& [name, secs] : l["via_s"].items())
      via += (via.empty() ? "" : ", ") + fmt::format("{} {:.0f} s", name, secs.get<double>());
    s += fmt::format("| {} | {:.0f} | {:.0f} | {:.0f} | {} | {} |\n", a.value("name", std::string()),
                     AssetsNumber(l, "direct_s"), AssetsNumber(l, "relayed_s"), AssetsNumber(l, "none_s"),
                     via.empty() ? "-" : via,
                     l["margin_min_db"].is_number() ? fmt::format("{:.1f}", l["margin_min_db"].get<double>()) : "-");
  }
  for (const nlohmann::json& a : r["assets"]) {
    if (!a.contains("link")) continue;
    s += fmt::format("\n**{}**, when it had a link and through whom:\n\n", a.value("name", std::string()));
    for (const nlohmann::json& iv : a["link"]["intervals"]) {
      s += fmt::format("- {} to {}: {}\n", AssetsClock(AssetsNumber(iv, "from_s")), AssetsClock(AssetsNumber(iv, "to_s")),
                       iv["route"].is_string() ? iv["route"].get<std::string>() : std::string("no link"));
    }
  }
  s += "\n## Plots\n\n";
  for (const std::string& f : plots.files) s += fmt::format("![{}]({})\n\n", f, f);
  for (const std::string& f : plots.not_drawn) s += fmt::format("- not drawn: {}\n", f);
  WriteTextFile(md, s);
}

}  // namespace selene::report

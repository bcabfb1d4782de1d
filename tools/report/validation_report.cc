#include "report/validation_report.h"

#include <algorithm>

#include <fmt/format.h>

namespace selene::report {

nlohmann::json ValidationJson(const io::ValidationReport& r) {
  nlohmann::json j = {{"lines", r.lines},     {"frames", r.frames},     {"violations", r.violations},
                      {"decoded", r.decoded}, {"rejected", r.rejected}};
  nlohmann::json counts = nlohmann::json::object(), dropped = nlohmann::json::object();
  for (int k = 0; k < static_cast<int>(io::ValidationRule::kCount); ++k) {
    const auto rule = static_cast<io::ValidationRule>(k);
    counts[io::RuleName(rule)] = r.counts[k];
    if (io::RuleDropsFrame(rule)) dropped[io::RuleName(rule)] = r.counts[k];
  }
  j["by_rule"] = counts;
  j["rejected_by_reason"] = dropped;
  nlohmann::json list = nlohmann::json::array();
  for (const io::Violation& v : r.kept)
    list.push_back({{"time_s", v.time_s}, {"rule", io::RuleName(v.rule)}, {"frame_id", v.frame_id},
                    {"frame", v.frame}, {"detail", v.detail}});
  j["first_violations"] = list;
  return j;
}

std::string ValidationSummary(const io::ValidationReport& r, const std::string& source) {
  std::string s = fmt::format("{}: {} frames ({} decoded, {} rejected), {} violations\n", source, r.frames, r.decoded,
                              r.rejected, r.violations);
  for (int k = 0; k < static_cast<int>(io::ValidationRule::kCount); ++k)
    if (r.counts[k] > 0) s += fmt::format("  {:<13} {}\n", io::RuleName(static_cast<io::ValidationRule>(k)), r.counts[k]);
  for (size_t k = 0; k < std::min<size_t>(r.kept.size(), 10); ++k)
    s += fmt::format("  {:.6f} {:<13} {}  {}\n", r.kept[k].time_s, io::RuleName(r.kept[k].rule), r.kept[k].frame,
                     r.kept[k].detail);
  return s;
}

}  // namespace selene::report

// The one way report files are written (report.json, validation files,
// sweep summaries, report.md): into a temporary file beside the target,
// checked, then renamed over it, so that a reader never sees half a file
// and a full disk or a missing folder is an error naming the file, never a
// silently truncated report.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace selene::report {

// Writes j (indented by 2) and a newline. Throws selene::Error naming the
// path when it cannot be written or renamed into place.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& j);
// The same for text.
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

}  // namespace selene::report

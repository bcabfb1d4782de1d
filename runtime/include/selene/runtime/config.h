// Scenario configuration: one schema, YAML files, command-line overrides.
//
// A Schema lists every key (dotted path, e.g. "time.step_s") with its type,
// default, unit, range and a line of help. Each module adds its own keys;
// the executable composes them. LoadConfig reads a YAML file (nested maps or
// dotted keys), applies "key=value" overrides, and checks everything against
// the schema. Every error is a selene::Error whose message names the file,
// the line and column, the key and what was expected; an unknown key comes
// with a "did you mean" suggestion.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace selene {

enum class FieldType { kBool, kInt, kDouble, kString, kEnum, kUtcTime, kPath };

// What a kPath key names. Relative paths are resolved when the value is
// read: a scenario file's against that file's folder, a --set value against
// the current directory. An input that does not exist is an error naming the
// key, its line, the path as written and as resolved.
enum class PathKind {
  kInputFile,       // must be an existing file
  kInputDirectory,  // must be an existing directory
  kOutput,          // created when needed (a cache root, an output folder)
};

using ConfigValue = std::variant<bool, int64_t, double, std::string>;

struct Field {
  std::string key;
  FieldType type = FieldType::kDouble;
  ConfigValue default_value;
  double min = -std::numeric_limits<double>::infinity();  // inclusive
  double max = std::numeric_limits<double>::infinity();   // inclusive
  std::vector<std::string> choices;  // kEnum
  PathKind path_kind = PathKind::kInputFile;  // kPath
  std::string unit;                  // shown in messages and the schema dump
  std::string help;
};

class Schema {
 public:
  Schema& AddBool(std::string key, bool def, std::string help);
  Schema& AddInt(std::string key, int64_t def, int64_t min, int64_t max, std::string unit, std::string help);
  Schema& AddDouble(std::string key, double def, double min, double max, std::string unit, std::string help);
  Schema& AddString(std::string key, std::string def, std::string help);
  Schema& AddEnum(std::string key, std::string def, std::vector<std::string> choices, std::string help);
  // A UTC instant written in ISO 8601; stored as text, read with GetUtcTaiNs.
  Schema& AddUtcTime(std::string key, std::string def, std::string help);
  // A file or folder (default: none, read as an empty path).
  Schema& AddPath(std::string key, PathKind kind, std::string help);
  // A list of maps (a top-level YAML sequence), each item checked against
  // item: its keys, types, ranges and defaults, with messages naming the
  // item ("assets[1].x_m"); read with Config::GetList. Absent: empty.
  // --set cannot reach into a list.
  Schema& AddList(std::string key, Schema item, std::string help);

  const Field* Find(std::string_view key) const;
  // A list key's item schema, or null.
  const Schema* FindList(std::string_view key) const;
  struct List {
    std::string key, help;
    std::shared_ptr<const Schema> item;
  };
  const std::vector<List>& lists() const { return lists_; }
  // True when some key starts with "prefix.".
  bool IsSection(std::string_view prefix) const;
  const std::vector<Field>& fields() const { return fields_; }
  // The closest key to a misspelt one, or "" when nothing is close.
  std::string Suggest(std::string_view key) const;
  // The keys directly under a section, for messages ("time" -> step_s, ...).
  std::vector<std::string> KeysUnder(std::string_view prefix) const;

 private:
  Schema& Add(Field field);
  std::vector<Field> fields_;
  std::vector<List> lists_;
};

// Validated values for every key of a schema.
class Config {
 public:
  bool GetBool(std::string_view key) const;
  int64_t GetInt(std::string_view key) const;
  double GetDouble(std::string_view key) const;
  const std::string& GetString(std::string_view key) const;  // kString, kEnum, kPath (resolved)
  // A kPath key, absolute and resolved; empty when not given.
  std::filesystem::path GetPath(std::string_view key) const;
  int64_t GetUtcTaiNs(std::string_view key) const;
  // Where the value came from: "default", "FILE:LINE" or "--set".
  const std::string& Origin(std::string_view key) const;
  const std::string& source() const { return source_; }
  const Schema& schema() const { return *schema_; }
  // A list key's items in file order (empty when absent). Each item is a
  // Config of the list's item schema; its Origin and source are the file's.
  const std::vector<Config>& GetList(std::string_view key) const;
  // "assets[1]" for an item of a list, "" for a scenario.
  const std::string& item_name() const { return item_name_; }

 private:
  friend class ConfigLoader;
  struct Entry {
    ConfigValue value;
    std::string origin;
  };
  const Entry& At(std::string_view key, FieldType type) const;
  const Schema* schema_ = nullptr;
  std::string source_;
  std::string item_name_;
  std::map<std::string, Entry, std::less<>> entries_;
  std::map<std::string, std::vector<Config>, std::less<>> lists_;
};

// Reads and validates a scenario file. The schema must outlive the Config.
Config LoadConfig(const Schema& schema, const std::filesystem::path& file,
                  const std::vector<std::string>& overrides = {});
// Same, from text; source_name stands for the file in messages.
Config LoadConfigFromString(const Schema& schema, std::string_view yaml, const std::string& source_name,
                            const std::vector<std::string>& overrides = {});

// Edit distance (Levenshtein), for suggestions.
size_t EditDistance(std::string_view a, std::string_view b);
// "; did you mean 'X'?" for the option nearest to got (within about a third
// of its length), or "" when none is near.
std::string DidYouMean(const std::vector<std::string>& options, std::string_view got);

// A human-readable listing of the schema: key, type, default, unit, range.
std::string DescribeSchema(const Schema& schema);
// The same as a Markdown page, one table per top-level section
// (docs/scenario-keys.md is this, generated).
std::string DescribeSchemaMarkdown(const Schema& schema);

}  // namespace selene

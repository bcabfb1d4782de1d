#include "selene/runtime/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "selene/runtime/check.h"
#include "selene/runtime/sim_time.h"

namespace selene {

// ---------------------------------------------------------------- schema

Schema& Schema::Add(Field field) {
  SELENE_DEMAND_MSG(Find(field.key) == nullptr && FindList(field.key) == nullptr, "schema key '{}' defined twice",
                    field.key);
  SELENE_DEMAND_MSG(!IsSection(field.key), "schema key '{}' is also a section", field.key);
  fields_.push_back(std::move(field));
  return *this;
}

namespace {
Field MakeField(std::string key, FieldType type, ConfigValue def, std::string unit, std::string help) {
  Field f;
  f.key = std::move(key);
  f.type = type;
  f.default_value = std::move(def);
  f.unit = std::move(unit);
  f.help = std::move(help);
  return f;
}
}  // namespace

Schema& Schema::AddBool(std::string key, bool def, std::string help) {
  return Add(MakeField(std::move(key), FieldType::kBool, def, "", std::move(help)));
}

Schema& Schema::AddInt(std::string key, int64_t def, int64_t min, int64_t max, std::string unit,
                       std::string help) {
  SELENE_DEMAND(min <= def && def <= max);
  Field f = MakeField(std::move(key), FieldType::kInt, def, std::move(unit), std::move(help));
  f.min = static_cast<double>(min);
  f.max = static_cast<double>(max);
  return Add(std::move(f));
}

Schema& Schema::AddDouble(std::string key, double def, double min, double max, std::string unit,
                          std::string help) {
  SELENE_DEMAND(min <= def && def <= max);
  Field f = MakeField(std::move(key), FieldType::kDouble, def, std::move(unit), std::move(help));
  f.min = min;
  f.max = max;
  return Add(std::move(f));
}

Schema& Schema::AddString(std::string key, std::string def, std::string help) {
  return Add(MakeField(std::move(key), FieldType::kString, std::move(def), "", std::move(help)));
}

Schema& Schema::AddEnum(std::string key, std::string def, std::vector<std::string> choices, std::string help) {
  SELENE_DEMAND(std::find(choices.begin(), choices.end(), def) != choices.end());
  Field f = MakeField(std::move(key), FieldType::kEnum, std::move(def), "", std::move(help));
  f.choices = std::move(choices);
  return Add(std::move(f));
}

Schema& Schema::AddUtcTime(std::string key, std::string def, std::string help) {
  ParseUtcIso8601(def);  // a bad default is a programming error; throws here
  return Add(MakeField(std::move(key), FieldType::kUtcTime, std::move(def), "UTC", std::move(help)));
}

Schema& Schema::AddPath(std::string key, PathKind kind, std::string help) {
  Field f = MakeField(std::move(key), FieldType::kPath, std::string(), "", std::move(help));
  f.path_kind = kind;
  return Add(std::move(f));
}

Schema& Schema::AddList(std::string key, Schema item, std::string help) {
  SELENE_DEMAND_MSG(Find(key) == nullptr && FindList(key) == nullptr && !IsSection(key),
                    "schema key '{}' defined twice", key);
  lists_.push_back({std::move(key), std::move(help), std::make_shared<const Schema>(std::move(item))});
  return *this;
}

const Schema* Schema::FindList(std::string_view key) const {
  for (const auto& l : lists_)
    if (l.key == key) return l.item.get();
  return nullptr;
}

const Field* Schema::Find(std::string_view key) const {
  for (const auto& f : fields_) {
    if (f.key == key) return &f;
  }
  return nullptr;
}

bool Schema::IsSection(std::string_view prefix) const {
  for (const auto& f : fields_) {
    if (f.key.size() > prefix.size() && f.key.compare(0, prefix.size(), prefix) == 0 &&
        f.key[prefix.size()] == '.')
      return true;
  }
  return false;
}

std::vector<std::string> Schema::KeysUnder(std::string_view prefix) const {
  std::vector<std::string> out;
  for (const auto& f : fields_) {
    if (f.key.size() > prefix.size() + 1 && f.key.compare(0, prefix.size(), prefix) == 0 &&
        f.key[prefix.size()] == '.') {
      std::string rest = f.key.substr(prefix.size() + 1);
      rest = rest.substr(0, rest.find('.'));
      if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
    }
  }
  return out;
}

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string DidYouMean(const std::vector<std::string>& options, std::string_view got) {
  std::string best;
  size_t best_d = std::max<size_t>(2, got.size() / 3) + 1;
  for (const auto& o : options) {
    const size_t d = EditDistance(got, o);
    if (d < best_d) best_d = d, best = o;
  }
  return best.empty() ? "" : fmt::format("; did you mean '{}'?", best);
}

std::string Schema::Suggest(std::string_view key) const {
  const auto last = [](std::string_view k) { return k.substr(k.rfind('.') + 1); };
  std::string best;
  size_t best_d = std::max<size_t>(2, key.size() / 3) + 1;
  for (const auto& f : fields_) {
    // The right name in the wrong section is the likeliest slip.
    if (last(f.key) == last(key)) return f.key;
    const size_t d = EditDistance(key, f.key);
    if (d < best_d) {
      best_d = d;
      best = f.key;
    }
  }
  return best;
}

// ---------------------------------------------------------------- config

const Config::Entry& Config::At(std::string_view key, FieldType type) const {
  const auto it = entries_.find(key);
  SELENE_DEMAND_MSG(it != entries_.end(), "config key '{}' is not in the schema", key);
  const Field* f = schema_->Find(key);
  SELENE_DEMAND_MSG(f->type == type || (type == FieldType::kString &&
                                        (f->type == FieldType::kEnum || f->type == FieldType::kPath)),
                    "config key '{}' read with the wrong type", key);
  return it->second;
}

bool Config::GetBool(std::string_view key) const { return std::get<bool>(At(key, FieldType::kBool).value); }
int64_t Config::GetInt(std::string_view key) const { return std::get<int64_t>(At(key, FieldType::kInt).value); }
double Config::GetDouble(std::string_view key) const {
  return std::get<double>(At(key, FieldType::kDouble).value);
}
const std::string& Config::GetString(std::string_view key) const {
  return std::get<std::string>(At(key, FieldType::kString).value);
}
std::filesystem::path Config::GetPath(std::string_view key) const {
  return std::filesystem::path(std::get<std::string>(At(key, FieldType::kPath).value));
}
int64_t Config::GetUtcTaiNs(std::string_view key) const {
  return ParseUtcIso8601(std::get<std::string>(At(key, FieldType::kUtcTime).value));
}
const std::vector<Config>& Config::GetList(std::string_view key) const {
  SELENE_DEMAND_MSG(schema_->FindList(key) != nullptr, "config list '{}' is not in the schema", key);
  static const std::vector<Config> kNone;
  const auto it = lists_.find(key);
  return it == lists_.end() ? kNone : it->second;
}

const std::string& Config::Origin(std::string_view key) const {
  const auto it = entries_.find(key);
  SELENE_DEMAND_MSG(it != entries_.end(), "config key '{}' is not in the schema", key);
  return it->second.origin;
}

namespace {

std::string Trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

std::string RangeText(const Field& f) {
  const bool has_min = std::isfinite(f.min), has_max = std::isfinite(f.max);
  std::string unit = f.unit.empty() ? "" : " " + f.unit;
  if (has_min && has_max) return fmt::format("{} <= {} <= {}{}", f.min, f.key, f.max, unit);
  if (has_min) return fmt::format("{} >= {}{}", f.key, f.min, unit);
  if (has_max) return fmt::format("{} <= {}{}", f.key, f.max, unit);
  return "any value";
}

const char* TypeName(FieldType t) {
  switch (t) {
    case FieldType::kBool: return "bool";
    case FieldType::kInt: return "integer";
    case FieldType::kDouble: return "number";
    case FieldType::kString: return "string";
    case FieldType::kEnum: return "choice";
    case FieldType::kUtcTime: return "UTC time";
    case FieldType::kPath: return "path";
  }
  return "?";
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// The first name of each key, in schema order, once.
std::vector<std::string> TopKeys(const Schema& schema) {
  std::vector<std::string> out;
  for (const auto& f : schema.fields()) {
    const std::string top = f.key.substr(0, f.key.find('.'));
    if (std::find(out.begin(), out.end(), top) == out.end()) out.push_back(top);
  }
  return out;
}


}  // namespace

// Walks the YAML tree and fills a Config. Errors carry "SOURCE:LINE:COL: ".
class ConfigLoader {
 public:
  ConfigLoader(const Schema& schema, std::string source, std::string item_name = "")
      : schema_(schema), item_(item_name.empty() ? "" : item_name + ".") {
    config_.schema_ = &schema;
    config_.source_ = std::move(source);
    config_.item_name_ = std::move(item_name);
    for (const auto& f : schema.fields()) config_.entries_[f.key] = {f.default_value, "default"};
  }

  void LoadYaml(std::string_view text) {
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text));
    } catch (const YAML::Exception& e) {
      throw Error(fmt::format("{}:{}:{}: YAML syntax error: {}", config_.source_, e.mark.line + 1,
                              e.mark.column + 1, e.msg));
    }
    if (root.IsNull()) return;  // an empty file: every key at its default
    if (!root.IsMap()) {
      throw Error(fmt::format("{}:{}:{}: expected a map of scenario keys at the top level", config_.source_,
                              root.Mark().line + 1, root.Mark().column + 1));
    }
    Walk(root, "");
  }

  void ApplyOverride(std::string_view assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      throw Error(fmt::format("--set '{}': expected key=value", assignment));
    }
    const std::string key = Trim(assignment.substr(0, eq));
    const std::string value = Trim(assignment.substr(eq + 1));
    const Field* f = schema_.Find(key);
    if (schema_.FindList(key) != nullptr)
      throw Error(fmt::format("--set {}: '{}' is a list of maps; write it in the scenario file", key, key));
    if (f == nullptr) {
      if (schema_.IsSection(key)) {
        throw Error(fmt::format("--set {}: '{}' is a section; set one of its keys ({})", key, key,
                                Join(schema_.KeysUnder(key))));
      }
      throw Error(fmt::format("--set: unknown key '{}'{}", key, SuggestText(key)));
    }
    Assign(*f, value, "--set", "--set ");
  }

  Config Take() { return std::move(config_); }

  // One item of a list: a map of the item schema's keys.
  void LoadItem(const YAML::Node& map) { Walk(map, ""); }

 private:
  std::string Where(const YAML::Mark& m) const {
    return fmt::format("{}:{}:{}: ", config_.source_, m.line + 1, m.column + 1);
  }

  std::string SuggestText(std::string_view key) const {
    const std::string s = schema_.Suggest(key);
    return s.empty() ? "" : fmt::format("; did you mean '{}'?", s);
  }

  void Walk(const YAML::Node& map, const std::string& prefix) {
    for (const auto& kv : map) {
      // copies: yaml-cpp's iterator yields a temporary pair, references into
      // it would dangle (AddressSanitizer: stack-use-after-scope)
      const YAML::Node k = kv.first;
      const YAML::Node v = kv.second;
      if (!k.IsScalar()) throw Error(Where(k.Mark()) + "keys must be plain names");
      const std::string path = prefix.empty() ? k.Scalar() : prefix + "." + k.Scalar();
      const std::string where = Where(k.Mark());
      if (const Schema* item = schema_.FindList(path)) {
        if (!seen_.insert(path).second) throw Error(where + fmt::format("duplicate key '{}'", path));
        if (v.IsNull()) continue;  // an empty list
        if (!v.IsSequence())
          throw Error(where + fmt::format("'{}' is a list; expected a sequence of maps (- key: value), got a {}",
                                          path, v.IsMap() ? "map" : "value"));
        std::vector<Config>& items = config_.lists_[path];
        for (size_t i = 0; i < v.size(); ++i) {
          const YAML::Node e = v[i];
          const std::string name = fmt::format("{}[{}]", path, i);
          if (!e.IsMap())
            throw Error(Where(e.Mark()) + fmt::format("{}: expected a map of its keys ({})", name,
                                                      Join(TopKeys(*item))));
          ConfigLoader sub(*item, config_.source_, name);
          sub.LoadItem(e);
          items.push_back(sub.Take());
        }
        continue;
      }
      if (const Field* f = schema_.Find(path)) {
        if (!seen_.insert(path).second) throw Error(where + fmt::format("duplicate key '{}{}'", item_, path));
        if (v.IsNull()) {
          throw Error(where + fmt::format("key '{}{}' has no value; expected a {}", item_, path, TypeName(f->type)));
        }
        if (!v.IsScalar()) {
          throw Error(where + fmt::format("key '{}{}': expected a {}, got a {}", item_, path, TypeName(f->type),
                                          v.IsMap() ? "map" : "list"));
        }
        Assign(*f, v.Scalar(), fmt::format("{}:{}", config_.source_, k.Mark().line + 1), where);
      } else if (schema_.IsSection(path)) {
        if (v.IsNull()) continue;  // an empty section
        if (!v.IsMap()) {
          throw Error(where + fmt::format("'{}' is a section; expected a map of its keys ({})", path,
                                          Join(schema_.KeysUnder(path))));
        }
        Walk(v, path);
      } else {
        throw Error(where + fmt::format("unknown key '{}{}'{}", item_, path, SuggestText(path)));
      }
    }
  }

  // Converts text to the field's type, checks the range, stores it.
  void Assign(const Field& f, const std::string& text, const std::string& origin, const std::string& where) {
    const auto bad = [&](const std::string& what) {
      throw Error(where + fmt::format("key '{}{}': {}", item_, f.key, what));
    };
    const std::string unit = f.unit.empty() ? "" : " (" + f.unit + ")";
    ConfigValue value;
    switch (f.type) {
      case FieldType::kBool: {
        static const std::set<std::string> kTrue{"true", "True", "TRUE", "yes", "Yes", "on", "On"};
        static const std::set<std::string> kFalse{"false", "False", "FALSE", "no", "No", "off", "Off"};
        if (kTrue.count(text)) value = true;
        else if (kFalse.count(text)) value = false;
        else bad(fmt::format("expected true or false, got '{}'", text));
        break;
      }
      case FieldType::kInt: {
        int64_t v = 0;
        const char* b = text.data() + (text.size() > 1 && text[0] == '+' && std::isdigit(static_cast<unsigned char>(text[1])) ? 1 : 0);
        const auto [p, ec] = std::from_chars(b, text.data() + text.size(), v);
        if (ec != std::errc() || p != text.data() + text.size() || text.empty())
          bad(fmt::format("expected an integer{}, got '{}'", unit, text));
        if (static_cast<double>(v) < f.min || static_cast<double>(v) > f.max)
          bad(fmt::format("value {} is out of range: expected {}", v, RangeText(f)));
        value = v;
        break;
      }
      case FieldType::kDouble: {
        double v = 0;
        // one leading '+' before a digit or a point; from_chars takes none
        const bool plus = text.size() > 1 && text[0] == '+' &&
                          (std::isdigit(static_cast<unsigned char>(text[1])) || text[1] == '.');
        const char* b = text.data() + (plus ? 1 : 0);
        const auto [p, ec] = std::from_chars(b, text.data() + text.size(), v);
        if (ec != std::errc() || p != text.data() + text.size() || text.empty())
          bad(fmt::format("expected a number{}, got '{}'", unit, text));
        if (!std::isfinite(v)) bad(fmt::format("expected a finite number{}, got '{}'", unit, text));
        if (v < f.min || v > f.max) bad(fmt::format("value {} is out of range: expected {}", v, RangeText(f)));
        value = v;
        break;
      }
      case FieldType::kString:
        value = text;
        break;
      case FieldType::kEnum:
        if (std::find(f.choices.begin(), f.choices.end(), text) == f.choices.end())
          bad(fmt::format("expected one of {}, got '{}'{}", Join(f.choices), text, DidYouMean(f.choices, text)));
        value = text;
        break;
      case FieldType::kPath:
        value = ResolvePath(f, text, origin == "--set", where);
        break;
      case FieldType::kUtcTime:
        try {
          ParseUtcIso8601(text);
        } catch (const Error& e) {
          bad(e.what());
        }
        value = text;
        break;
    }
    config_.entries_[f.key] = {std::move(value), origin};
  }

  // A path as written, made absolute: against the scenario file's folder,
  // or the current directory for --set (and for text with no file behind
  // it). An input that is not there is an error saying both forms.
  std::string ResolvePath(const Field& f, const std::string& text, bool from_set, const std::string& where) const {
    if (text.empty()) return {};
    namespace fs = std::filesystem;
    const fs::path written(text);
    std::error_code ec;
    fs::path base = from_set ? fs::path() : fs::path(config_.source_).parent_path();
    base = base.empty() ? fs::current_path(ec) : fs::absolute(base, ec);
    const fs::path resolved = written.is_absolute() ? written.lexically_normal() : (base / written).lexically_normal();
    const auto missing = [&](const char* what) {
      if (written.is_absolute())
        throw Error(where + fmt::format("key '{}{}': {} '{}' not found", item_, f.key, what, resolved.string()));
      throw Error(where + fmt::format("key '{}{}': {} '{}' not found: relative to {} ({}) it is '{}'", item_, f.key,
                                      what, text,
                                      from_set ? "the current directory" : "the scenario's folder", base.string(),
                                      resolved.string()) +
                  (from_set ? "" : "; paths in a scenario file are relative to the file"));
    };
    if (f.path_kind == PathKind::kInputFile) {
      if (!fs::exists(resolved, ec)) missing("file");
      if (fs::is_directory(resolved, ec))
        throw Error(where + fmt::format("key '{}{}': '{}' is a directory; expected a file", item_, f.key,
                                        resolved.string()));
    } else if (f.path_kind == PathKind::kInputDirectory) {
      if (!fs::exists(resolved, ec)) missing("directory");
      if (!fs::is_directory(resolved, ec))
        throw Error(where + fmt::format("key '{}{}': '{}' is not a directory", item_, f.key, resolved.string()));
    }
    return resolved.string();
  }

  const Schema& schema_;
  std::string item_;  // "assets[1]." inside a list's item, for messages
  Config config_;
  std::set<std::string> seen_;
};

Config LoadConfigFromString(const Schema& schema, std::string_view yaml, const std::string& source_name,
                            const std::vector<std::string>& overrides) {
  ConfigLoader loader(schema, source_name);
  loader.LoadYaml(yaml);
  for (const auto& o : overrides) loader.ApplyOverride(o);
  return loader.Take();
}

Config LoadConfig(const Schema& schema, const std::filesystem::path& file,
                  const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    throw Error(fmt::format("{}: scenario file not found", file.string()));
  }
  if (std::filesystem::is_directory(file, ec)) {
    throw Error(fmt::format("{}: is a directory; expected a scenario file (.yaml)", file.string()));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open scenario file", file.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return LoadConfigFromString(schema, text.str(), file.string(), overrides);
}

namespace {

std::string DefaultText(const Field& f) {
  return std::visit(
      [](const auto& v) -> std::string {
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, bool>) return v ? "true" : "false";
        else if constexpr (std::is_same_v<V, std::string>) return v.empty() ? "\"\"" : v;
        else return fmt::format("{}", v);
      },
      f.default_value);
}

// "|" inside a table cell would end it
std::string Cell(std::string s) {
  for (size_t at = s.find('|'); at != std::string::npos; at = s.find('|', at + 2)) s.replace(at, 1, "\\|");
  return s;
}

}  // namespace

std::string DescribeSchemaMarkdown(const Schema& schema) {
  std::string out =
      "# Scenario keys\n\n"
      "Every key a scenario file may set, with its type, default, unit and range. Generated by\n"
      "`build/selene scenario schema --markdown > docs/scenario-keys.md`; do not edit by hand.\n"
      "Paths are relative to the scenario file; `--set key=value` overrides any key.\n";
  std::string section = "\x01";
  for (const auto& f : schema.fields()) {
    const std::string top = f.key.find('.') == std::string::npos ? "(top level)" : f.key.substr(0, f.key.find('.'));
    if (top != section) {
      section = top;
      out += fmt::format("\n## {}\n\n| key | type | default | range | what |\n|---|---|---|---|---|\n", top);
    }
    std::string range;
    if (f.type == FieldType::kInt || f.type == FieldType::kDouble) {
      // an integer's bound beyond 2^53 is "no bound" to a reader
      const auto bound = [&](double v) { return std::isfinite(v) && (f.type != FieldType::kInt || std::abs(v) < 9e15); };
      const auto text = [&](double v) {
        return f.type == FieldType::kInt ? fmt::format("{}", static_cast<int64_t>(v)) : fmt::format("{}", v);
      };
      const bool lo = bound(f.min), hi = bound(f.max);
      range = lo && hi ? text(f.min) + " .. " + text(f.max) : lo ? ">= " + text(f.min) : hi ? "<= " + text(f.max) : "";
      if (!f.unit.empty() && !range.empty()) range += " " + f.unit;
    }
    if (f.type == FieldType::kEnum) range = Join(f.choices);
    const std::string unit = f.unit.empty() || f.type == FieldType::kUtcTime ? "" : " " + f.unit;
    out += fmt::format("| `{}` | {} | `{}`{} | {} | {} |\n", f.key, TypeName(f.type), Cell(DefaultText(f)), unit,
                       Cell(range), Cell(f.help));
  }
  for (const Schema::List& l : schema.lists()) {
    // a list's items: a table of their keys under the list's own section
    std::string items = DescribeSchemaMarkdown(*l.item);
    items = items.substr(items.find("\n## "));
    std::string body;
    for (size_t at = 0; at < items.size();) {
      const size_t end = items.find('\n', at);
      std::string line = items.substr(at, end == std::string::npos ? std::string::npos : end - at);
      at = end == std::string::npos ? items.size() : end + 1;
      if (line.rfind("## ", 0) == 0) continue;  // the item schema's own sections
      if (line.rfind("| `", 0) == 0) line = "| `" + l.key + "[]." + line.substr(3);
      // one table: the item schema's first header only
      if (line.rfind("| key |", 0) == 0 && body.find("| key |") != std::string::npos) continue;
      if (line.rfind("|---", 0) == 0 && body.find("|---") != std::string::npos) continue;
      body += line + "\n";
    }
    while (body.size() > 1 && body[0] == '\n') body.erase(0, 1);
    out += fmt::format("\n## {} (a list)\n\n{}\n\n{}", l.key, l.help, body);
  }
  return out;
}

std::string DescribeSchema(const Schema& schema) {
  std::string out;
  for (const auto& f : schema.fields()) {
    const std::string def = DefaultText(f);
    std::string range;
    if (f.type == FieldType::kInt || f.type == FieldType::kDouble) range = "  [" + RangeText(f) + "]";
    if (f.type == FieldType::kEnum) range = "  {" + Join(f.choices) + "}";
    out += fmt::format("{:<28} {:<9} default {}{}{}\n    {}\n", f.key, TypeName(f.type), def,
                       f.unit.empty() || f.type == FieldType::kUtcTime ? "" : " " + f.unit, range, f.help);
  }
  for (const Schema::List& l : schema.lists()) {
    out += fmt::format("{:<28} {:<9}\n    {}\n", l.key, "list", l.help);
    std::string items = DescribeSchema(*l.item);
    for (size_t at = 0; at < items.size();) {
      const size_t end = items.find('\n', at);
      const std::string line = items.substr(at, end - at);
      at = end + 1;
      out += (line.rfind("    ", 0) == 0 ? line : l.key + "[]." + line) + "\n";
    }
  }
  return out;
}

}  // namespace selene

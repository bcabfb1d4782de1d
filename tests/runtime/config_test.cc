#include "selene/runtime/config.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/runtime/runtime_params.h"
#include "support.h"

namespace selene {
namespace {

namespace fs = std::filesystem;

class ConfigTest : public ::testing::Test {
 protected:
  ConfigTest() { AddRuntimeSchema(&schema_); }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path p = selene_test::TempPath(name);
    std::ofstream(p) << text;
    return p;
  }

  // The message of the selene::Error that loading throws.
  std::string ErrorOf(const fs::path& file, const std::vector<std::string>& sets = {}) {
    try {
      LoadConfig(schema_, file, sets);
    } catch (const Error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for " << file;
    return {};
  }

  Schema schema_;
};

// One test per class of error, each asserting the whole message.

TEST_F(ConfigTest, MissingFile) {
  EXPECT_EQ(ErrorOf("/nonexistent/dir/scenario.yaml"), "/nonexistent/dir/scenario.yaml: scenario file not found");
}

TEST_F(ConfigTest, YamlSyntaxErrorNamesTheLine) {
  // duration_s is indented by one space: it fits neither map.
  const auto p = Write("syntax.yaml", "name: x\ntime:\n  step_s: 0.01\n duration_s: 5\n");
  EXPECT_EQ(ErrorOf(p), p.string() + ":4:2: YAML syntax error: end of map not found");
  const auto q = Write("syntax_flow.yaml", "name: x\ntime:\n  step_s: [0.01\n  duration_s: 5\n");
  const std::string msg = ErrorOf(q);
  EXPECT_EQ(msg.rfind(q.string() + ":4:", 0), 0u) << msg;
  EXPECT_NE(msg.find("YAML syntax error: end of sequence flow not found"), std::string::npos) << msg;
}

TEST_F(ConfigTest, UnknownKeySuggestsTheNearestOne) {
  const auto p = Write("unknown.yaml", "name: x\ntime:\n  stepp: 0.02\n");
  EXPECT_EQ(ErrorOf(p), p.string() + ":3:3: unknown key 'time.stepp'; did you mean 'time.step_s'?");
  const auto q = Write("wrong_section.yaml", "loop:\n  step_s: 0.02\n");
  EXPECT_EQ(ErrorOf(q), q.string() + ":2:3: unknown key 'loop.step_s'; did you mean 'time.step_s'?");
  const auto r = Write("far.yaml", "vehicle_colour: red\n");
  EXPECT_EQ(ErrorOf(r), r.string() + ":1:1: unknown key 'vehicle_colour'");
}

TEST_F(ConfigTest, ValueOutOfRange) {
  const auto p = Write("range.yaml", "time:\n  step_s: 5\n");
  EXPECT_EQ(ErrorOf(p),
            p.string() + ":2:3: key 'time.step_s': value 5 is out of range: expected 1e-05 <= time.step_s <= 1 s");
  const auto q = Write("range_int.yaml", "loop: {rt_priority: 120}\n");
  EXPECT_EQ(ErrorOf(q),
            q.string() + ":1:8: key 'loop.rt_priority': value 120 is out of range: expected 0 <= loop.rt_priority <= 99");
}

TEST_F(ConfigTest, WrongType) {
  const auto p = Write("type.yaml", "time:\n  duration_s: long\n");
  EXPECT_EQ(ErrorOf(p), p.string() + ":2:3: key 'time.duration_s': expected a number (s), got 'long'");
  const auto q = Write("type_int.yaml", "seed: 1.5\n");
  EXPECT_EQ(ErrorOf(q), q.string() + ":1:1: key 'seed': expected an integer, got '1.5'");
  const auto r = Write("type_bool.yaml", "loop:\n  lock_memory: maybe\n");
  EXPECT_EQ(ErrorOf(r), r.string() + ":2:3: key 'loop.lock_memory': expected true or false, got 'maybe'");
  const auto s = Write("type_map.yaml", "time:\n  step_s:\n    a: 1\n");
  EXPECT_EQ(ErrorOf(s), s.string() + ":2:3: key 'time.step_s': expected a number, got a map");
  const auto t = Write("type_section.yaml", "time: 5\n");
  EXPECT_EQ(ErrorOf(t), t.string() +
                            ":1:1: 'time' is a section; expected a map of its keys (epoch_utc, step_s, duration_s)");
  const auto u = Write("type_enum.yaml", "loop:\n  mode: batc\n");
  EXPECT_EQ(ErrorOf(u), u.string() + ":2:3: key 'loop.mode': expected one of realtime, batch, got 'batc'; did you "
                                     "mean 'batch'?");
  const auto v = Write("type_time.yaml", "time:\n  epoch_utc: 2026-02-30T00:00:00Z\n");
  EXPECT_EQ(ErrorOf(v), v.string() + ":2:3: key 'time.epoch_utc': invalid UTC time '2026-02-30T00:00:00Z': day out "
                                     "of range for the month (expected ISO 8601 like 2026-01-01T00:00:00Z)");
  const auto x = Write("type_sign.yaml", "time:\n  duration_s: +-5\n");
  EXPECT_EQ(ErrorOf(x), x.string() + ":2:3: key 'time.duration_s': expected a number (s), got '+-5'");
  EXPECT_EQ(LoadConfigFromString(schema_, "seed: +5\ntime: {duration_s: +2.5}\n", "x.yaml").GetInt("seed"), 5);
  const auto w = Write("type_null.yaml", "seed:\n");
  EXPECT_EQ(ErrorOf(w), w.string() + ":1:1: key 'seed' has no value; expected a integer");
}

TEST_F(ConfigTest, DuplicateKeyIsAnError) {
  const auto p = Write("dup.yaml", "seed: 1\ntime.step_s: 0.01\ntime:\n  step_s: 0.02\n");
  EXPECT_EQ(ErrorOf(p), p.string() + ":4:3: duplicate key 'time.step_s'");
}

TEST_F(ConfigTest, TopLevelMustBeAMap) {
  const auto p = Write("list.yaml", "- a\n- b\n");
  EXPECT_EQ(ErrorOf(p), p.string() + ":1:1: expected a map of scenario keys at the top level");
}

TEST_F(ConfigTest, DefaultsNestedAndDottedKeysAndOrigins) {
  const auto p = Write("ok.yaml", "name: demo\ntime:\n  step_s: 0.002\nloop.mode: batch\n");
  const Config c = LoadConfig(schema_, p);
  EXPECT_EQ(c.GetString("name"), "demo");
  EXPECT_DOUBLE_EQ(c.GetDouble("time.step_s"), 0.002);
  EXPECT_EQ(c.GetString("loop.mode"), "batch");
  EXPECT_DOUBLE_EQ(c.GetDouble("time.duration_s"), 60.0);
  EXPECT_EQ(c.Origin("time.step_s"), p.string() + ":3");
  EXPECT_EQ(c.Origin("time.duration_s"), "default");
  const Config empty = LoadConfigFromString(schema_, "", "empty.yaml");
  EXPECT_EQ(empty.GetString("name"), "unnamed");
}

TEST_F(ConfigTest, SetOverridesAnyKeyAndIsValidatedTheSameWay) {
  const auto p = Write("set.yaml", "time:\n  step_s: 0.01\n");
  const Config c = LoadConfig(schema_, p, {"time.step_s=0.001", "seed = 42", "loop.lock_memory=true"});
  EXPECT_DOUBLE_EQ(c.GetDouble("time.step_s"), 0.001);
  EXPECT_EQ(c.GetInt("seed"), 42);
  EXPECT_TRUE(c.GetBool("loop.lock_memory"));
  EXPECT_EQ(c.Origin("seed"), "--set");
  EXPECT_EQ(ErrorOf(p, {"time.stepp=1"}), "--set: unknown key 'time.stepp'; did you mean 'time.step_s'?");
  EXPECT_EQ(ErrorOf(p, {"time.step_s"}), "--set 'time.step_s': expected key=value");
  EXPECT_EQ(ErrorOf(p, {"time.step_s=2"}),
            "--set key 'time.step_s': value 2 is out of range: expected 1e-05 <= time.step_s <= 1 s");
  EXPECT_EQ(ErrorOf(p, {"loop=1"}),
            "--set loop: 'loop' is a section; set one of its keys (mode, real_time_factor, spin_us, nap_us, "
            "rt_priority, cpu, lock_memory, rover_threads)");
}

// Paths in a scenario are relative to its folder, on the command line to
// the current directory; an input that is not there names the key, the line,
// the path as written and as resolved.
TEST_F(ConfigTest, PathsResolveAgainstTheScenarioFolderAndMustExist) {
  schema_.AddPath("p.file", PathKind::kInputFile, "an input file");
  schema_.AddPath("p.dir", PathKind::kInputDirectory, "an input folder");
  schema_.AddPath("p.out", PathKind::kOutput, "made when needed");
  const fs::path dir = selene_test::TempPath("paths");
  fs::create_directories(dir / "sub" / "data");
  std::ofstream(dir / "sub" / "data" / "x.csv") << "1\n";
  const fs::path scen = dir / "sub" / "s.yaml";
  std::ofstream(scen) << "p:\n  file: data/x.csv\n  dir: data\n  out: ../made/here\n";
  const Config c = LoadConfig(schema_, scen);
  EXPECT_EQ(c.GetPath("p.file"), (dir / "sub" / "data" / "x.csv").lexically_normal());
  EXPECT_EQ(c.GetPath("p.dir"), (dir / "sub" / "data").lexically_normal());
  EXPECT_EQ(c.GetPath("p.out"), (dir / "made" / "here").lexically_normal());
  EXPECT_TRUE(LoadConfig(schema_, Write("nopaths.yaml", "name: x\n")).GetPath("p.file").empty());

  std::ofstream(scen) << "p:\n  file: ../../vehicle/ler.yaml\n";
  EXPECT_EQ(ErrorOf(scen), scen.string() + ":2:3: key 'p.file': file '../../vehicle/ler.yaml' not found: relative to "
                               "the scenario's folder (" + (dir / "sub").string() + ") it is '" +
                               (dir.parent_path() / "vehicle" / "ler.yaml").lexically_normal().string() +
                               "'; paths in a scenario file are relative to the file");
  std::ofstream(scen) << "p: {dir: data/x.csv}\n";
  EXPECT_EQ(ErrorOf(scen), scen.string() + ":1:5: key 'p.dir': '" + (dir / "sub" / "data" / "x.csv").string() +
                               "' is not a directory");
  std::ofstream(scen) << "p: {file: data}\n";
  EXPECT_EQ(ErrorOf(scen), scen.string() + ":1:5: key 'p.file': '" + (dir / "sub" / "data").string() +
                               "' is a directory; expected a file");
  // --set: relative to where selene runs
  std::ofstream(scen) << "name: x\n";
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  const Config set = LoadConfig(schema_, scen, {"p.file=sub/data/x.csv"});
  EXPECT_EQ(set.GetPath("p.file"), (dir / "sub" / "data" / "x.csv").lexically_normal());
  const std::string err = ErrorOf(scen, {"p.file=data/x.csv"});
  fs::current_path(cwd);
  EXPECT_EQ(err, "--set key 'p.file': file 'data/x.csv' not found: relative to the current directory (" +
                     dir.string() + ") it is '" + (dir / "data" / "x.csv").string() + "'");
}

TEST(Schema, AListOfMapsIsCheckedItemByItem) {
  Schema item;
  item.AddString("name", "", "a name");
  item.AddDouble("x_m", 1, -10, 10, "m", "where");
  Schema s;
  s.AddInt("n", 0, 0, 9, "", "a number");
  s.AddList("things", item, "a list");
  const Config c = LoadConfigFromString(s, "n: 2\nthings:\n  - {name: a}\n  - name: b\n    x_m: -3\n", "f.yaml");
  const std::vector<Config>& t = c.GetList("things");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].GetString("name"), "a");
  EXPECT_EQ(t[0].GetDouble("x_m"), 1);  // the item's default
  EXPECT_EQ(t[1].GetDouble("x_m"), -3);
  EXPECT_EQ(t[1].Origin("x_m"), "f.yaml:5");
  EXPECT_EQ(t[1].item_name(), "things[1]");
  EXPECT_TRUE(LoadConfigFromString(s, "n: 1\n", "f.yaml").GetList("things").empty());
  const auto error = [&](const std::string& yaml, const std::vector<std::string>& sets = {}) {
    try {
      LoadConfigFromString(s, yaml, "f.yaml", sets);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("things:\n  - {name: a, x_m: 11}\n"),
            "f.yaml:2:15: key 'things[0].x_m': value 11 is out of range: expected -10 <= x_m <= 10 m");
  EXPECT_EQ(error("things:\n  - {name: a}\n  - {nam: b}\n"),
            "f.yaml:3:6: unknown key 'things[1].nam'; did you mean 'name'?");
  EXPECT_EQ(error("things:\n  - 3\n"), "f.yaml:2:5: things[0]: expected a map of its keys (name, x_m)");
  EXPECT_EQ(error("things: {name: a}\n"),
            "f.yaml:1:1: 'things' is a list; expected a sequence of maps (- key: value), got a map");
  EXPECT_EQ(error("", {"things=1"}), "--set things: 'things' is a list of maps; write it in the scenario file");
  // the listings name the items' keys under the list
  EXPECT_NE(DescribeSchemaMarkdown(s).find("| `things[].x_m` | number | `1` m | -10 .. 10 m | where |"),
            std::string::npos)
      << DescribeSchemaMarkdown(s);
  EXPECT_NE(DescribeSchema(s).find("things[].name"), std::string::npos);
}

TEST(Schema, SuggestAndEditDistance) {
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
  Schema s;
  s.AddDouble("vehicle.mass_kg", 1, 0, 10, "kg", "mass");
  EXPECT_EQ(s.Suggest("vehicle.mas_kg"), "vehicle.mass_kg");
  EXPECT_EQ(s.Suggest("mass_kg"), "vehicle.mass_kg");
  EXPECT_EQ(s.Suggest("colour"), "");
  EXPECT_TRUE(s.IsSection("vehicle"));
  EXPECT_FALSE(s.IsSection("vehicle.mass_kg"));
  EXPECT_FALSE(s.IsSection("vehic"));
}

TEST(Schema, DescribeListsEveryKey) {
  Schema s;
  AddRuntimeSchema(&s);
  const std::string text = DescribeSchema(s);
  for (const auto& f : s.fields()) {
    EXPECT_NE(text.find(f.key), std::string::npos) << f.key;
    EXPECT_FALSE(f.help.empty()) << f.key;
  }
  EXPECT_NE(text.find("[1e-05 <= time.step_s <= 1 s]"), std::string::npos) << text;
}

}  // namespace
}  // namespace selene

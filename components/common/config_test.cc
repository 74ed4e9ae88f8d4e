#include "components/common/config.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

struct ChildConfig {
  int count = 2;
  double weight = 0.5;
};

void declare_config(ChildConfig& c, ConfigDeclarer& d) {
  d.name("ChildConfig");
  d.field("count", c.count).at_least(0);
  d.field("weight", c.weight).in_range(0.0, 1.0);
}

struct CameraConfig {
  std::string name = "front";
  double fx_px = 320.0;
};

void declare_config(CameraConfig& c, ConfigDeclarer& d) {
  d.name("CameraConfig");
  d.field("name", c.name).non_empty();
  d.field("fx_px", c.fx_px, "px").greater_than(0.0);
}

struct MapConfig {
  double resolution_m = 0.1;
  double max_ray_length_m = 5.0;
  int pixel_stride = 4;
  int64_t seed = 7;
  uint32_t queue_size = 8;
  float alpha = 0.25f;
  bool enabled = true;
  std::optional<double> time_cap_s;
  std::string mode = "tsdf";
  std::vector<double> weights{1.0, 2.0};
  std::vector<std::string> labels;
  Eigen::Vector3d box_min_m{-10.0, -10.0, 0.0};
  Eigen::Vector3d box_max_m{10.0, 10.0, 3.0};
  ChildConfig child;
  std::vector<CameraConfig> cameras{CameraConfig{}};
};

void declare_config(MapConfig& c, ConfigDeclarer& d) {
  d.name("MapConfig");
  d.field("resolution_m", c.resolution_m, "m").in_range(0.01, 1.0);
  d.field("max_ray_length_m", c.max_ray_length_m, "m").greater_than(0.0);
  d.field("pixel_stride", c.pixel_stride, "px").at_least(1);
  d.field("seed", c.seed);
  d.field("queue_size", c.queue_size).in_range(1, 1000);
  d.field("alpha", c.alpha).in_range(0.0, 1.0);
  d.field("enabled", c.enabled);
  d.field("time_cap_s", c.time_cap_s, "s").greater_than(0.0);
  d.field("mode", c.mode).one_of({"tsdf", "occupancy"});
  d.field("weights", c.weights).at_least(0.0);
  d.field("labels", c.labels);
  d.field("box_min_m", c.box_min_m, "m");
  d.field("box_max_m", c.box_max_m, "m");
  d.nested("child", c.child);
  d.nested("cameras", c.cameras);
  d.check((c.box_min_m.array() < c.box_max_m.array()).all(), "box_min_m must be < box_max_m");
}

Result<MapConfig> load(const std::string& yaml) { return load_config_from_string<MapConfig>(yaml); }

TEST(Config, EmptyDocumentKeepsDefaults) {
  auto r = load("");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const MapConfig& c = r.value();
  EXPECT_DOUBLE_EQ(c.resolution_m, 0.1);
  EXPECT_EQ(c.pixel_stride, 4);
  EXPECT_FALSE(c.time_cap_s.has_value());
  EXPECT_EQ(c.mode, "tsdf");
  EXPECT_EQ(c.weights, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(c.child.count, 2);
  ASSERT_EQ(c.cameras.size(), 1u);
  EXPECT_EQ(c.cameras[0].name, "front");
}

TEST(Config, LoadsAllTypesAndKeepsMissingDefaults) {
  auto r = load(R"(
resolution_m: 0.05
pixel_stride: 2
seed: -9000000000
queue_size: 16
alpha: 0.5
enabled: false
time_cap_s: 12.5
mode: occupancy
weights: [0.5, 0, 3]
labels: [chair, "sofa bed"]
box_min_m: [-1, -2, 0]
child: {count: 5}
cameras:
  - {name: left, fx_px: 100}
  - {name: right}
)");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const MapConfig& c = r.value();
  EXPECT_DOUBLE_EQ(c.resolution_m, 0.05);
  EXPECT_DOUBLE_EQ(c.max_ray_length_m, 5.0);  // default kept
  EXPECT_EQ(c.pixel_stride, 2);
  EXPECT_EQ(c.seed, -9000000000LL);
  EXPECT_EQ(c.queue_size, 16u);
  EXPECT_FLOAT_EQ(c.alpha, 0.5f);
  EXPECT_FALSE(c.enabled);
  ASSERT_TRUE(c.time_cap_s.has_value());
  EXPECT_DOUBLE_EQ(*c.time_cap_s, 12.5);
  EXPECT_EQ(c.mode, "occupancy");
  EXPECT_EQ(c.weights, (std::vector<double>{0.5, 0.0, 3.0}));
  EXPECT_EQ(c.labels, (std::vector<std::string>{"chair", "sofa bed"}));
  EXPECT_EQ(c.box_min_m, Eigen::Vector3d(-1, -2, 0));
  EXPECT_EQ(c.box_max_m, Eigen::Vector3d(10, 10, 3));
  EXPECT_EQ(c.child.count, 5);
  EXPECT_DOUBLE_EQ(c.child.weight, 0.5);
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.cameras[0].name, "left");
  EXPECT_DOUBLE_EQ(c.cameras[0].fx_px, 100.0);
  EXPECT_EQ(c.cameras[1].name, "right");
  EXPECT_DOUBLE_EQ(c.cameras[1].fx_px, 320.0);  // element starts from defaults
}

TEST(Config, OptionalNullMeansUnset) {
  auto r = load("time_cap_s: ~\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r.value().time_cap_s.has_value());
  auto r2 = load("time_cap_s:\n");
  ASSERT_TRUE(r2.ok()) << r2.error().message;
  EXPECT_FALSE(r2.value().time_cap_s.has_value());
}

TEST(Config, OptionalIsCheckedWhenSet) {
  auto r = load("time_cap_s: -1\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("time_cap_s: must be > 0, got -1"), std::string::npos)
      << r.error().message;
}

TEST(Config, UnknownKeyRejectedByName) {
  auto r = load("pixle_stride: 3\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("pixle_stride: unknown key"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("did you mean 'pixel_stride'?"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("line 1:1"), std::string::npos) << r.error().message;
}

TEST(Config, UnknownNestedKeyNamesPath) {
  auto r = load("child:\n  cuont: 3\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("child.cuont: unknown key"), std::string::npos)
      << r.error().message;
  auto r2 = load("cameras:\n  - {name: a}\n  - {nmae: b}\n");
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("cameras[1].nmae: unknown key"), std::string::npos)
      << r2.error().message;
}

TEST(Config, KeyPathPrefix) {
  YAML::Node root = YAML::Load("mapping:\n  pixel_stride: 0\n  pixle_stride: 1\n");
  auto r = load_config<MapConfig>(root["mapping"], "mapping");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("mapping.pixel_stride: must be >= 1, got 0"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("mapping.pixle_stride: unknown key"), std::string::npos)
      << r.error().message;
}

TEST(Config, SectionOfString) {
  auto r = load_config_from_string<MapConfig>(
      "explorer:\n  mapping:\n    pixel_stride: 0\nother: 1\n", "explorer.mapping");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(
      r.error().message.find("explorer.mapping.pixel_stride: must be >= 1, got 0 (line 3:19)"),
      std::string::npos)
      << r.error().message;
  auto missing = load_config_from_string<MapConfig>("other: 1\n", "mapping");
  ASSERT_TRUE(missing.ok());
  EXPECT_EQ(missing.value().pixel_stride, 4);
}

TEST(Config, RangeViolations) {
  struct Case {
    const char* yaml;
    const char* expected;
  };
  const Case cases[] = {
      {"resolution_m: 2", "resolution_m: must be in [0.01, 1], got 2"},
      {"resolution_m: 0.001", "resolution_m: must be in [0.01, 1], got 0.001"},
      {"pixel_stride: 0", "pixel_stride: must be >= 1, got 0"},
      {"max_ray_length_m: 0", "max_ray_length_m: must be > 0, got 0"},
      {"queue_size: 0", "queue_size: must be in [1, 1000], got 0"},
      {"mode: voxels", "mode: must be one of {tsdf, occupancy}, got 'voxels'"},
      {"weights: [1, -2]", "weights[1]: must be >= 0, got -2"},
      {"child: {weight: 1.5}", "child.weight: must be in [0, 1], got 1.5"},
      {"cameras: [{name: ''}]", "cameras[0].name: must not be empty"},
      {"box_min_m: [0, 0, 5]", "config: box_min_m must be < box_max_m"},
  };
  for (const Case& c : cases) {
    auto r = load(c.yaml);
    ASSERT_FALSE(r.ok()) << c.yaml;
    EXPECT_NE(r.error().message.find(c.expected), std::string::npos)
        << c.yaml << " -> " << r.error().message;
  }
}

TEST(Config, WrongTypes) {
  struct Case {
    const char* yaml;
    const char* expected;
  };
  const Case cases[] = {
      {"resolution_m: abc", "resolution_m: expected a number, got 'abc'"},
      {"resolution_m: [1]", "resolution_m: expected a number, got a list"},
      {"resolution_m: .nan", "resolution_m: expected a finite number, got '.nan'"},
      {"resolution_m: ~", "resolution_m: expected a number, got null"},
      {"pixel_stride: 1.5", "pixel_stride: expected an integer, got '1.5'"},
      {"pixel_stride: 99999999999", "pixel_stride: integer '99999999999' out of range"},
      {"queue_size: -1", "queue_size: expected a non-negative integer, got '-1'"},
      {"enabled: maybe", "enabled: expected a boolean (true/false), got 'maybe'"},
      {"mode: {a: 1}", "mode: expected a string, got a map"},
      {"box_min_m: [1, 2]", "box_min_m: expected a list of 3 numbers, got 2"},
      {"box_min_m: [1, x, 2]", "box_min_m[1]: expected a number, got 'x'"},
      {"weights: 3", "weights: expected a list of numbers, got '3'"},
      {"child: 3", "child: expected a map, got '3'"},
      {"cameras: {name: x}", "cameras: expected a list, got a map"},
      {"[1, 2]", "config: expected a map of config keys, got a list"},
  };
  for (const Case& c : cases) {
    auto r = load(c.yaml);
    ASSERT_FALSE(r.ok()) << c.yaml;
    EXPECT_NE(r.error().message.find(c.expected), std::string::npos)
        << c.yaml << " -> " << r.error().message;
  }
}

TEST(Config, ReportsAllErrorsAndDuplicates) {
  auto r = load("pixel_stride: 0\nmode: x\npixel_stride: 2\n");
  ASSERT_FALSE(r.ok());
  const std::string& m = r.error().message;
  EXPECT_NE(m.find("pixel_stride: must be >= 1"), std::string::npos) << m;
  EXPECT_NE(m.find("mode: must be one of"), std::string::npos) << m;
  EXPECT_NE(m.find("pixel_stride: duplicate key"), std::string::npos) << m;
}

TEST(Config, IntegerFormats) {
  auto r = load("pixel_stride: +3\nseed: 0x10\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().pixel_stride, 3);
  EXPECT_EQ(r.value().seed, 16);
}

class ConfigFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() /
        ("sage_config_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(ConfigFileTest, LoadsSectionWithFileLocations) {
  const std::string p =
      write("explorer.yaml", "mapping:\n  resolution_m: 0.2\n  pixel_stride: 0\n");
  auto r = load_config_file<MapConfig>(p, "mapping");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("mapping.pixel_stride: must be >= 1, got 0 (" + p + ":3:17)"),
            std::string::npos)
      << r.error().message;

  const std::string ok = write("ok.yaml", "mapping:\n  resolution_m: 0.2\n");
  auto r2 = load_config_file<MapConfig>(ok, "mapping");
  ASSERT_TRUE(r2.ok()) << r2.error().message;
  EXPECT_DOUBLE_EQ(r2.value().resolution_m, 0.2);
}

TEST_F(ConfigFileTest, MissingFile) {
  auto r = load_config_file<MapConfig>((dir_ / "nope.yaml").string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("cannot open config file"), std::string::npos);
  EXPECT_NE(r.error().message.find("nope.yaml"), std::string::npos);
}

TEST_F(ConfigFileTest, SyntaxErrorHasLine) {
  const std::string p = write("bad.yaml", "a: 1\nb: [1, 2\nc: 3\n");
  auto r = load_config_file<MapConfig>(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(p + ":"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("YAML syntax error"), std::string::npos) << r.error().message;
}

TEST(Config, ValidateInCodeConfigs) {
  MapConfig c;
  EXPECT_TRUE(validate(c).ok());
  c.pixel_stride = 0;
  c.time_cap_s = 0.0;
  c.child.weight = -1;
  c.cameras.push_back(CameraConfig{"", -1.0});
  Status s = validate(c);
  ASSERT_FALSE(s.ok());
  const std::string& m = s.error().message;
  EXPECT_NE(m.find("pixel_stride: must be >= 1, got 0"), std::string::npos) << m;
  EXPECT_NE(m.find("time_cap_s: must be > 0, got 0"), std::string::npos) << m;
  EXPECT_NE(m.find("child.weight: must be in [0, 1], got -1"), std::string::npos) << m;
  EXPECT_NE(m.find("cameras[1].name: must not be empty"), std::string::npos) << m;
  EXPECT_NE(m.find("cameras[1].fx_px: must be > 0, got -1"), std::string::npos) << m;

  MapConfig nan;
  nan.resolution_m = std::nan("");
  Status s2 = validate(nan);
  ASSERT_FALSE(s2.ok());
  EXPECT_NE(s2.error().message.find("resolution_m: must be finite, got nan"), std::string::npos)
      << s2.error().message;
}

TEST(Config, DescribeHasValuesUnitsAndIndentation) {
  MapConfig c;
  c.time_cap_s = 30.0;
  const std::string d = describe_config(c);
  EXPECT_NE(d.find("MapConfig:\n"), std::string::npos) << d;
  EXPECT_NE(d.find("  resolution_m: 0.1 m  (in [0.01, 1])"), std::string::npos) << d;
  EXPECT_NE(d.find("  pixel_stride: 4 px  (>= 1)"), std::string::npos) << d;
  EXPECT_NE(d.find("  time_cap_s: 30 s  (> 0)"), std::string::npos) << d;
  EXPECT_NE(d.find("  mode: tsdf  (one of {tsdf, occupancy})"), std::string::npos) << d;
  EXPECT_NE(d.find("  alpha: 0.25"), std::string::npos) << d;
  EXPECT_NE(d.find("  box_min_m: [-10, -10, 0] m"), std::string::npos) << d;
  EXPECT_NE(d.find("  labels: []"), std::string::npos) << d;
  EXPECT_NE(d.find("  child (ChildConfig):\n    count: 2"), std::string::npos) << d;
  EXPECT_NE(d.find("  cameras[0] (CameraConfig):\n    name: front"), std::string::npos) << d;
  EXPECT_NE(d.find("    fx_px: 320 px"), std::string::npos) << d;

  MapConfig unset;
  EXPECT_NE(describe_config(unset).find("  time_cap_s: unset [s]"), std::string::npos);
}

struct Floaty {
  float gain = 0.1f;
  std::optional<int> limit;
  std::vector<int> ids{1, 2};
};
void declare_config(Floaty& c, ConfigDeclarer& d) {
  d.field("gain", c.gain);
  d.field("limit", c.limit).at_least(0);
  d.field("ids", c.ids).size_is(2);
}

TEST(Config, FloatOptionalIntAndSize) {
  EXPECT_NE(describe_config(Floaty{}).find("gain: 0.1\n"), std::string::npos)
      << describe_config(Floaty{});
  auto r = load_config_from_string<Floaty>("limit: 3\nids: [4, 5]\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().limit, 3);
  auto bad = load_config_from_string<Floaty>("ids: [1]\ngain: 1e50\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("ids: must have 2 elements, got 1"), std::string::npos)
      << bad.error().message;
  EXPECT_NE(bad.error().message.find("gain: number 1e+50 out of range"), std::string::npos)
      << bad.error().message;
}

}  // namespace
}  // namespace sage::common

namespace sage::common {
namespace {
#ifndef NDEBUG
struct Twice {
  int a = 0;
};
void declare_config(Twice& c, ConfigDeclarer& d) {
  d.field("a", c.a);
  d.field("a", c.a);
}
TEST(ConfigDeathTest, KeyDeclaredTwiceAsserts) {
  EXPECT_DEATH((void)validate(Twice{}), "declared twice");
}
#endif
}  // namespace
}  // namespace sage::common

#include "sim/scene/categories.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace sage::sim {
namespace {

using Set = std::set<std::string>;

const CategoryTable& table() { return CategoryTable::default_table(); }

TEST(Categories, SynonymsAndPlurals) {
  EXPECT_EQ(relevant_categories("chair"), Set{"Chair"});
  EXPECT_EQ(relevant_categories("chairs"), Set{"Chair"});
  EXPECT_EQ(relevant_categories("Chair"), Set{"Chair"});
  EXPECT_EQ(relevant_categories("  A   Chair "), Set{"Chair"});
  EXPECT_EQ(relevant_categories("couch"), Set{"Sofa"});
  EXPECT_EQ(relevant_categories("sofas"), Set{"Sofa"});
  EXPECT_EQ(relevant_categories("painting"), Set{"Picture"});
  EXPECT_EQ(relevant_categories("pictures"), Set{"Picture"});
  EXPECT_EQ(relevant_categories("shelves"), Set{"Shelf"});
  EXPECT_EQ(relevant_categories("bookshelf"), Set{"Bookcase"});
  EXPECT_EQ(relevant_categories("mirror"), Set{"Mirror"});
  EXPECT_EQ(relevant_categories("beds"), Set{"Bed"});
  EXPECT_EQ(relevant_categories("television"), Set{"TV"});
  EXPECT_EQ(relevant_categories("dining_table"), Set{"DiningTable"});
  EXPECT_EQ(relevant_categories("DiningTable"), Set{"DiningTable"});
  EXPECT_EQ(relevant_categories("coffee-table"), Set{"CoffeeTable"});
  // A generic word may target several (kinds of) categories.
  EXPECT_EQ(relevant_categories("table"), (Set{"CoffeeTable", "DiningTable", "SideTable"}));
  // "Others" (small ProcTHOR types) resolve by their split name, plural with "es".
  EXPECT_EQ(relevant_categories("alarm clock"), Set{"AlarmClock"});
  EXPECT_EQ(relevant_categories("boxes"), Set{"Box"});
  EXPECT_TRUE(relevant_categories("spaceship").empty());
  EXPECT_TRUE(relevant_categories("").empty());
}

TEST(Categories, RelatedAreNotTargets) {
  const Set chair = relevant_categories("chair");
  EXPECT_EQ(chair.count("ArmChair"), 0u);
  EXPECT_EQ(chair.count("Sofa"), 0u);
  const auto rel = table().related("Chair");
  EXPECT_NE(std::find(rel.begin(), rel.end(), "ArmChair"), rel.end());
  EXPECT_NE(std::find(rel.begin(), rel.end(), "Sofa"), rel.end());
  EXPECT_EQ(std::find(rel.begin(), rel.end(), "Chair"), rel.end());
  const auto tables = table().related("DiningTable");
  EXPECT_NE(std::find(tables.begin(), tables.end(), "Desk"), tables.end());
  EXPECT_NE(std::find(tables.begin(), tables.end(), "CoffeeTable"), tables.end());
  EXPECT_TRUE(table().related("Apple").empty());
}

TEST(Categories, ExplicitTargetsOverrideTheQuery) {
  auto t = table().relevant_categories("chair", {"Chair", "armchair"});
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t, (Set{"ArmChair", "Chair"}));
  auto none = table().relevant_categories("chair", {});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(*none, Set{"Chair"});
  auto bad = table().relevant_categories("chair", {"Chair", "Unicorn"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("Unicorn"), std::string::npos);
}

TEST(Categories, ProcthorTypesAndSizes) {
  EXPECT_EQ(table().from_procthor_type("ShelvingUnit"), "Shelf");
  EXPECT_EQ(table().from_procthor_type("Painting"), "Picture");
  EXPECT_EQ(table().from_procthor_type("HousePlant"), "Plant");
  EXPECT_EQ(table().from_procthor_type("Television"), "TV");
  EXPECT_EQ(table().from_procthor_type("FloorLamp"), "Lamp");
  EXPECT_EQ(table().from_procthor_type("Apple"), "Apple");
  EXPECT_FALSE(table().from_procthor_type("Spaceship").has_value());
  const auto bed = table().typical_size("Bed");
  ASSERT_TRUE(bed.has_value());
  EXPECT_NEAR(bed->y(), 2.24, 1e-9);  // length front-to-back
  EXPECT_FALSE(table().typical_size("Spaceship").has_value());
  // Every category has a positive size; the required canonical ones exist.
  for (const char* c : {"Chair", "ArmChair", "Sofa", "DiningTable", "CoffeeTable", "Desk", "Bed",
                        "Shelf", "Bookcase", "Picture", "Mirror", "TV", "Plant", "Lamp", "Toilet",
                        "Sink", "Fridge", "Cabinet", "Dresser"}) {
    EXPECT_NE(table().find(c), nullptr) << c;
  }
  for (const auto& c : table().categories()) EXPECT_GT(c.typical_size.minCoeff(), 0.0) << c.name;
}

TEST(Categories, ParseErrorsAndDataDirOverride) {
  auto dup = CategoryTable::parse("categories:\n  - {name: A}\n  - {name: A}\n", "dup.yaml");
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.error().message.find("dup.yaml"), std::string::npos);
  auto size = CategoryTable::parse("categories:\n  - {name: A, size: [1, 2]}\n", "s.yaml");
  ASSERT_FALSE(size.ok());
  EXPECT_NE(size.error().message.find("size"), std::string::npos);
  EXPECT_FALSE(CategoryTable::load("/nonexistent/categories.yaml").ok());

  const char* env = std::getenv("SAGE_SIM_DATA_DIR");
  const std::string old_env = env != nullptr ? env : "";
  const std::string old = sim_data_dir();
  const auto dir = std::filesystem::temp_directory_path() / "sage_sim_data_override";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "categories.yaml") << "categories:\n  - {name: Widget, synonyms: [gizmo]}\n";
  setenv("SAGE_SIM_DATA_DIR", dir.c_str(), 1);
  EXPECT_EQ(sim_data_dir(), dir.string());
  auto custom = CategoryTable::load(sim_data_dir() + "/categories.yaml");
  ASSERT_TRUE(custom.ok());
  EXPECT_EQ(custom->relevant_categories("gizmos"), Set{"Widget"});
  if (old_env.empty()) {
    unsetenv("SAGE_SIM_DATA_DIR");
  } else {
    setenv("SAGE_SIM_DATA_DIR", old_env.c_str(), 1);
  }
  EXPECT_EQ(sim_data_dir(), old);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::sim

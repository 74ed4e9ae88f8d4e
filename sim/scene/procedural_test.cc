#include "sim/scene/procedural.h"

#include <cstdio>
#include <map>
#include <queue>
#include <set>

#include <gtest/gtest.h>

#include "sim/scene/categories.h"
#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

bool same_box(const OrientedBox& a, const OrientedBox& b) {
  return a.center == b.center && a.R_world_box == b.R_world_box && a.half_extents == b.half_extents;
}

bool identical(const Scene& a, const Scene& b) {
  if (a.structure.size() != b.structure.size() || a.objects.size() != b.objects.size() ||
      a.rooms.size() != b.rooms.size() || a.doorways.size() != b.doorways.size() ||
      a.start_candidates.size() != b.start_candidates.size()) {
    return false;
  }
  for (size_t i = 0; i < a.structure.size(); ++i) {
    if (!same_box(a.structure[i], b.structure[i]) || a.structure_kind[i] != b.structure_kind[i]) {
      return false;
    }
  }
  for (size_t i = 0; i < a.objects.size(); ++i) {
    const auto& x = a.objects[i];
    const auto& y = b.objects[i];
    if (x.instance_id != y.instance_id || x.category != y.category || x.source_id != y.source_id ||
        !same_box(x.bounds, y.bounds) || x.parts.size() != y.parts.size()) {
      return false;
    }
    for (size_t k = 0; k < x.parts.size(); ++k) {
      if (!same_box(x.parts[k], y.parts[k])) return false;
    }
  }
  for (size_t i = 0; i < a.start_candidates.size(); ++i) {
    if (a.start_candidates[i].position != b.start_candidates[i].position) return false;
  }
  return true;
}

Scene gen(uint64_t seed, GenParams p = {}) {
  auto s = generate_house(seed, p);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return std::move(s).value();
}

std::vector<Scene> test_scenes() {
  std::vector<Scene> out;
  for (uint64_t seed = 0; seed < 12; ++seed) out.push_back(gen(seed));
  GenParams office;
  office.style = "office";
  out.push_back(gen(77, office));
  for (const auto& n : builtin_scene_names()) out.push_back(std::move(builtin_scene(n)).value());
  return out;
}

const std::vector<Scene>& scenes() {
  static const std::vector<Scene> s = test_scenes();
  return s;
}

TEST(Procedural, DeterministicForASeed) {
  const Scene a = gen(42), b = gen(42), c = gen(43);
  EXPECT_TRUE(identical(a, b));
  EXPECT_FALSE(identical(a, c));
  EXPECT_EQ(a.name, "gen:42");
  // Built-ins are fixed seeds of the same generator.
  auto h = builtin_scene("house");
  ASSERT_TRUE(h.ok());
  auto h2 = builtin_scene("house");
  EXPECT_TRUE(identical(*h, *h2));
}

TEST(Procedural, EveryRoomReachableThroughWideDoors) {
  for (const Scene& s : scenes()) {
    SCOPED_TRACE(s.name);
    std::map<std::string, std::vector<std::string>> adj;
    for (const auto& d : s.doorways) {
      EXPECT_GE(d.width, 0.9);
      EXPECT_GE(d.height, 2.0);
      EXPECT_FALSE(d.closed);
      adj[d.room0].push_back(d.room1);
      adj[d.room1].push_back(d.room0);
      // The doorway and 0.6 m either side are flyable for a 0.3 m-radius drone.
      const Eigen::Vector2d mid = 0.5 * (d.a + d.b);
      const Eigen::Vector2d along = (d.b - d.a).normalized();
      const Eigen::Vector2d normal(-along.y(), along.x());
      for (const double off : {-0.6, 0.0, 0.6}) {
        const Eigen::Vector2d p = mid + off * normal;
        EXPECT_FALSE(collides(s, {p.x(), p.y(), 1.0}, 0.3)) << d.id << " offset " << off;
      }
    }
    ASSERT_FALSE(s.rooms.empty());
    std::set<std::string> seen = {s.rooms[0].id};
    std::queue<std::string> q;
    q.push(s.rooms[0].id);
    while (!q.empty()) {
      const std::string r = q.front();
      q.pop();
      for (const auto& n : adj[r]) {
        if (seen.insert(n).second) q.push(n);
      }
    }
    EXPECT_EQ(seen.size(), s.rooms.size());
    EXPECT_GE(s.rooms.size(), 3u);
  }
}

TEST(Procedural, CeilingAndFreeSpace) {
  for (const Scene& s : scenes()) {
    SCOPED_TRACE(s.name);
    for (const auto& r : s.rooms) {
      EXPECT_GE(r.ceiling_height, 2.5);
      EXPECT_LE(r.ceiling_height, 3.0);
    }
    ASSERT_FALSE(s.start_candidates.empty());
    for (const auto& st : s.start_candidates) EXPECT_FALSE(collides(s, st.position, 0.3));
  }
}

TEST(Procedural, ObjectsDoNotIntersectWallsOrEachOther) {
  for (const Scene& s : scenes()) {
    SCOPED_TRACE(s.name);
    ASSERT_FALSE(s.objects.empty());
    for (const auto& o : s.objects) {
      const AxisAlignedBox a = aabb_of(o.bounds);
      EXPECT_GE(a.min.z(), -1e-9) << o.source_id;
      EXPECT_TRUE(s.task_box.contains(a.min) && s.task_box.contains(a.max)) << o.source_id;
      for (size_t i = 0; i < s.structure.size(); ++i) {
        for (const auto& p : o.parts) {
          EXPECT_FALSE(overlaps(p, s.structure[i], 0.005))
              << o.source_id << " vs " << to_string(s.structure_kind[i]) << " " << i;
        }
      }
    }
    for (size_t i = 0; i < s.objects.size(); ++i) {
      for (size_t j = i + 1; j < s.objects.size(); ++j) {
        EXPECT_FALSE(overlaps(s.objects[i].bounds, s.objects[j].bounds, 0.01))
            << s.objects[i].source_id << " vs " << s.objects[j].source_id;
      }
    }
  }
}

TEST(Procedural, CompoundFurnitureAndPlausiblePlacement) {
  for (const Scene& s : scenes()) {
    SCOPED_TRACE(s.name);
    for (const auto& o : s.objects) {
      EXPECT_GE(o.instance_id, 1);
      const size_t n = o.parts.size();
      if (o.category == "Chair") {
        EXPECT_EQ(n, 6u);
      } else if (o.category == "DiningTable" || o.category == "CoffeeTable") {
        EXPECT_EQ(n, 5u);
      } else if (o.category == "Bed") {
        EXPECT_EQ(n, 2u);
      } else if (o.category == "Shelf" || o.category == "Bookcase") {
        EXPECT_GE(n, 5u);
      }
      for (const auto& p : o.parts) {
        const AxisAlignedBox pa = aabb_of(p), ba = aabb_of(o.bounds);
        EXPECT_TRUE((pa.min.array() >= ba.min.array() - 1e-9).all() &&
                    (pa.max.array() <= ba.max.array() + 1e-9).all());
      }
      // Wall decor hangs on a wall: within 6 cm of a wall box, off the floor.
      if (o.category == "Picture" || o.category == "Mirror") {
        EXPECT_GT(aabb_of(o.bounds).min.z(), 0.5);
        double best = 1e9;
        for (size_t i = 0; i < s.structure.size(); ++i) {
          if (s.structure_kind[i] == SurfaceKind::kWall) {
            best = std::min(best, distance(s.structure[i], o.bounds.center));
          }
        }
        EXPECT_LT(best, 0.06) << o.source_id;
      }
    }
  }
}

TEST(Procedural, Builtins) {
  std::set<std::string> all_categories;
  const auto& table = CategoryTable::default_table();
  for (const auto& name : builtin_scene_names()) {
    auto s = load_scene("builtin:" + name);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->name, "builtin:" + name);
    const double v = explorable_volume(*s, 0.1);
    std::printf(
        "builtin:%s  rooms %zu  doors %zu  objects %zu  explorable %.1f m^3  "
        "task box %.1f m^3\n  ",
        name.c_str(), s->rooms.size(), s->doorways.size(), s->objects.size(), v,
        s->task_box.volume());
    for (const auto& [c, n] : category_counts(*s)) {
      std::printf("%s=%d ", c.c_str(), n);
      all_categories.insert(c);
    }
    std::printf("\n");
    EXPECT_GE(v, 250.0);
    EXPECT_LE(v, 330.0);
    // Query categories have paper-like instance counts.
    auto count = [&](const char* query) {
      const auto cats = table.relevant_categories(query);
      int n = 0;
      for (const auto& o : s->objects) n += static_cast<int>(cats.count(o.category));
      return n;
    };
    EXPECT_GE(count("chair"), 4);
    EXPECT_LE(count("chair"), 20);
    const int decor = count("picture") + count("mirror");
    EXPECT_GE(decor, 3);
    EXPECT_LE(decor, 20);
    EXPECT_GE(count("shelf") + count("table"), 2);
    EXPECT_GE(s->objects.size(), 25u);
  }
  EXPECT_GE(all_categories.size(), 12u);
  for (const auto& c : all_categories) EXPECT_NE(table.find(c), nullptr) << c;
}

TEST(Procedural, BadParams) {
  GenParams p;
  p.door_width = 0.7;
  EXPECT_FALSE(generate_house(1, p).ok());
  p = {};
  p.style = "castle";
  EXPECT_FALSE(generate_house(1, p).ok());
  p = {};
  p.ceiling = 3.5;
  EXPECT_FALSE(generate_house(1, p).ok());
  EXPECT_FALSE(builtin_scene("castle").ok());
}

}  // namespace
}  // namespace sage::sim

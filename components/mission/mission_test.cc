#include "components/mission/mission.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "components/mission/mission_flags.h"

namespace sage::mission {
namespace {

TEST(Mission, ParsesATaskBox) {
  auto b = parse_task_box("-1.5,-2,0,3.5,2,2.5");
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->min_m, Eigen::Vector3d(-1.5, -2, 0));
  EXPECT_EQ(b->max_m, Eigen::Vector3d(3.5, 2, 2.5));
  EXPECT_DOUBLE_EQ(b->volume_m3(), 5.0 * 4.0 * 2.5);
}

TEST(Mission, RejectsMalformedTaskBoxesWithTheReason) {
  EXPECT_NE(parse_task_box("1,2,3").error().message.find("3 numbers, expected 6"),
            std::string::npos);
  EXPECT_NE(parse_task_box("0,0,0,1,x,1").error().message.find("'x' is not a finite number"),
            std::string::npos);
  EXPECT_NE(parse_task_box("0,0,0,1,nan,1").error().message.find("not a finite"),
            std::string::npos);
  EXPECT_NE(parse_task_box("0,0,0,1,1,").error().message.find("not a finite"), std::string::npos);
  EXPECT_NE(parse_task_box("0,0,2,1,1,1").error().message.find("axis z"), std::string::npos);
}

TEST(Mission, PlannersRoundTripAndUnknownOnesAreNamed) {
  for (Planner p : {Planner::kSage, Planner::kFalcon, Planner::kSemantics, Planner::kSagePaper}) {
    EXPECT_EQ(parse_planner(to_string(p)).value(), p);
  }
  EXPECT_NE(parse_planner("FALCON").error().message.find("unknown planner 'FALCON'"),
            std::string::npos);
}

TEST(Mission, ValidatesQueriesPerCommand) {
  MissionRequest r;
  r.command = Command::kStart;
  EXPECT_FALSE(validate(r).ok());
  r.queries = {{"chair"}};
  EXPECT_TRUE(validate(r).ok());
  r.queries = {{std::string("ch\nair")}};
  EXPECT_FALSE(validate(r).ok());
  r.queries = {{std::string(257, 'a')}};
  EXPECT_FALSE(validate(r).ok());
  r.command = Command::kStop;
  EXPECT_TRUE(validate(r).ok());
  r.command = Command::kSetQuery;
  r.queries = {{""}};
  EXPECT_FALSE(validate(r).ok());
}

TEST(Mission, QueriesParseWithTheirWeightsAndRoundTrip) {
  EXPECT_EQ(parse_query("chair").value(), (Query{"chair", 1.0}));
  EXPECT_EQ(parse_query("fire extinguisher:2").value(), (Query{"fire extinguisher", 2.0}));
  EXPECT_EQ(parse_query("a:b").value(), (Query{"a:b", 1.0}));  // not a number: part of the text
  EXPECT_EQ(parse_query("exit sign: 0.25").value(), (Query{"exit sign", 0.25}));
  EXPECT_NE(parse_query("door:0").error().message.find("weight"), std::string::npos);
  EXPECT_NE(parse_query("door:-1").error().message.find("weight"), std::string::npos);
  EXPECT_NE(parse_query("door:101").error().message.find("weight"), std::string::npos);
  EXPECT_NE(parse_query("door:nan").error().message.find("weight"), std::string::npos);
  EXPECT_NE(parse_query(":2").error().message.find("empty"), std::string::npos);
  EXPECT_FALSE(parse_query("").ok());
  for (const Query& q :
       {Query{"chair", 1.0}, Query{"tv", 0.1}, Query{"a b:c", 3.75}, Query{"x", 1.0 / 3.0}}) {
    EXPECT_EQ(parse_query(to_string(q)).value(), q) << to_string(q);
  }
  EXPECT_EQ(query_label({{"chair", 1.0}, {"fire extinguisher", 2.0}}),
            "chair, fire extinguisher:2");
  EXPECT_EQ(query_label({}), "");
}

TEST(Mission, SeveralQueriesAreValidatedTogether) {
  MissionRequest r;
  r.queries = {{"chair", 1.0}, {"door", 2.0}};
  EXPECT_TRUE(validate(r).ok());
  r.queries.push_back({"chair", 3.0});
  EXPECT_NE(validate(r).error().message.find("'chair' is given twice"), std::string::npos);
  r.queries.pop_back();
  r.queries[1].weight = 0.0;
  EXPECT_NE(validate(r).error().message.find("weight"), std::string::npos);
  r.queries[1].weight = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(validate(r).ok());
  r.queries.clear();
  for (size_t k = 0; k <= kMaxQueries; ++k) r.queries.push_back({"q" + std::to_string(k), 1.0});
  EXPECT_NE(validate(r).error().message.find("at most 8 queries"), std::string::npos);
  for (Command c : {Command::kSetQuery, Command::kAddQuery, Command::kRemoveQuery}) {
    r.command = c;
    r.queries = {{"door", 1.0}};
    EXPECT_TRUE(validate(r).ok()) << to_string(c);
    r.queries.clear();
    EXPECT_NE(validate(r).error().message.find("needs a query"), std::string::npos) << to_string(c);
  }
}

TEST(Mission, OnlyTheSemanticPlannersNeedAQuery) {
  MissionRequest r;
  r.command = Command::kStart;
  for (Planner p : {Planner::kSage, Planner::kSemantics, Planner::kSagePaper}) {
    r.planner = p;
    const auto s = validate(r);
    ASSERT_FALSE(s.ok()) << to_string(p);
    EXPECT_NE(s.error().message.find("needs a query"), std::string::npos) << s.error().message;
  }
  r.planner = Planner::kFalcon;
  EXPECT_TRUE(validate(r).ok());  // geometric: no query
  r.queries = {{"chair"}};
  EXPECT_TRUE(validate(r).ok());  // ignored by falcon, but well formed
  r.queries = {{"ch\nair"}};
  EXPECT_FALSE(validate(r).ok());
}

TEST(Mission, ATaskBoxMustBeFiniteAndNonEmpty) {
  MissionRequest r;
  r.queries = {{"chair"}};
  r.box = TaskBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)};
  EXPECT_TRUE(validate(r).ok());
  r.box->max_m.z() = 0.0;
  EXPECT_FALSE(validate(r).ok());
  r.box->max_m.z() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(validate(r).ok());
  r.box->max_m.z() = 1.0;
  r.box->min_m.x() = std::nan("");
  EXPECT_FALSE(validate(r).ok());
}

TEST(Mission, KeepOutBoxesAreBoundedFiniteAndNonEmpty) {
  MissionRequest r;
  r.queries = {{"chair"}};
  r.keep_out.push_back(TaskBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)});
  EXPECT_TRUE(validate(r).ok());
  r.keep_out.push_back(TaskBox{Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(1, 1, 1)});
  auto s = validate(r);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("keep-out box 2 must be finite"), std::string::npos);
  r.keep_out.back().min_m.x() = std::nan("");
  EXPECT_FALSE(validate(r).ok());
  r.keep_out.assign(kMaxKeepOutBoxes + 1,
                    TaskBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)});
  s = validate(r);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("at most 16 keep-out boxes"), std::string::npos);
}

TEST(Mission, ATimeBudgetIsFiniteAndNotNegative) {
  MissionRequest r;
  r.queries = {{"chair"}};
  r.time_budget_s = 120.0;
  EXPECT_TRUE(validate(r).ok());
  for (double bad : {-1.0, std::nan(""), 1e9}) {
    r.time_budget_s = bad;
    auto s = validate(r);
    ASSERT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.error().message.find("time budget"), std::string::npos);
  }
}

TEST(Mission, SearchModeNeedsAClipPlannerAndACount) {
  EXPECT_EQ(parse_mode("search").value(), Mode::kSearch);
  EXPECT_EQ(parse_mode("map").value(), Mode::kMap);
  EXPECT_FALSE(parse_mode("find").ok());
  MissionRequest r;
  r.queries = {{"chair"}};
  r.mode = Mode::kSearch;
  EXPECT_TRUE(validate(r).ok());
  r.search_count = 0;
  EXPECT_FALSE(validate(r).ok());
  r.search_count = 2;
  r.planner = Planner::kFalcon;
  auto s = validate(r);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("search mode needs"), std::string::npos);
}

TEST(MissionFlags, TheOptionsParseAndWriteBackExactly) {
  const std::vector<std::string> args{
      "--keep-out", "0.1,0.2,0,1.5,2,2.6", "--budget-s", "90.5", "--mode", "search", "--count", "3",
      "--id"};
  MissionRequest r;
  common::ArgCursor a(args);
  int taken = 0;
  while (a.next()) taken += parse_mission_option(a, r) ? 1 : 0;
  EXPECT_EQ(taken, 4);  // --id is not a mission option
  ASSERT_EQ(r.keep_out.size(), 1u);
  EXPECT_EQ(r.keep_out[0].min_m, Eigen::Vector3d(0.1, 0.2, 0));
  EXPECT_EQ(r.time_budget_s, 90.5);
  EXPECT_EQ(r.mode, Mode::kSearch);
  EXPECT_EQ(r.search_count, 3u);
  const auto flags = mission_option_flags(r);
  MissionRequest back;
  common::ArgCursor b(flags);
  while (b.next()) EXPECT_TRUE(parse_mission_option(b, back)) << b.current();
  EXPECT_EQ(back.keep_out[0].max_m, r.keep_out[0].max_m);
  EXPECT_EQ(back.time_budget_s, r.time_budget_s);
  EXPECT_EQ(back.mode, r.mode);
  EXPECT_EQ(back.search_count, r.search_count);
  EXPECT_TRUE(mission_option_flags(MissionRequest{}).empty());  // defaults: no flags
  const std::vector<std::string> bad{"--keep-out", "1,2,3"};
  common::ArgCursor c(bad);
  c.next();
  EXPECT_THROW(parse_mission_option(c, r), std::invalid_argument);
}

TEST(Mission, StateNamesMatchTheIdlConstants) {
  EXPECT_EQ(state_name(0), "IDLE");
  EXPECT_EQ(state_name(4), "EXEC_TRAJ");
  EXPECT_EQ(state_name(7), "FAILED");
  EXPECT_EQ(state_name(9), "unknown(9)");
  EXPECT_TRUE(is_terminal_state(5));
  EXPECT_FALSE(is_terminal_state(4));
}

}  // namespace
}  // namespace sage::mission

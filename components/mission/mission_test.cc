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
  r.query = "chair";
  EXPECT_TRUE(validate(r).ok());
  r.query = std::string("ch\nair");
  EXPECT_FALSE(validate(r).ok());
  r.query = std::string(257, 'a');
  EXPECT_FALSE(validate(r).ok());
  r.command = Command::kStop;
  EXPECT_TRUE(validate(r).ok());
  r.command = Command::kSetQuery;
  r.query = "";
  EXPECT_FALSE(validate(r).ok());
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
  r.query = "chair";
  EXPECT_TRUE(validate(r).ok());  // ignored by falcon, but well formed
  r.query = "ch\nair";
  EXPECT_FALSE(validate(r).ok());
}

TEST(Mission, ATaskBoxMustBeFiniteAndNonEmpty) {
  MissionRequest r;
  r.query = "chair";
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
  r.query = "chair";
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
  r.query = "chair";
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
  r.query = "chair";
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

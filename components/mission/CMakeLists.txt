# sage_mission: mission requests (validated) and state names; core (no DDS). The operator's
# CLI over DDS, sage-mission, lives in components/cli (adapters may use DDS).
sage_library(NAME sage_mission CORE
  SOURCES mission.cc mission_flags.cc goal_decision.cc found_report.cc
  DEPS sage_common nlohmann_json::nlohmann_json)
sage_test(NAME mission_test SOURCES mission_test.cc found_report_test.cc DEPS sage_mission)

# sage_mission: mission requests (validated) and state names; core (no DDS).
# sage-mission: the operator's CLI over DDS (start / stop / query / status).
sage_library(NAME sage_mission CORE SOURCES mission.cc DEPS sage_common)
sage_test(NAME mission_test SOURCES mission_test.cc DEPS sage_mission)
sage_executable(NAME sage-mission SOURCES mission_main.cc DEPS sage_mission sage_transport)

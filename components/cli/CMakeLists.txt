# Command-line tools (adapters: they may use DDS).
sage_executable(NAME sage-topic SOURCES topic_main.cc DEPS sage_transport)
sage_executable(NAME sage-mission SOURCES mission_main.cc
  DEPS sage_mission sage_mapping sage_semantics_memory sage_codec sage_transport
    nlohmann_json::nlohmann_json)

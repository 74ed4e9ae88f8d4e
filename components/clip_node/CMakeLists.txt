# sage-clip-server: the DDS adapter of the CLIP encoders (components/clip, and the
# simulation oracle of sim/oracle when the simulator is built), plus the sage-clip tool.
# The configuration and encoder factory are core: components/clip/server_config.h.
sage_library(NAME sage_clip_node
  SOURCES clip_node.cc
  DEPS sage_clip_server_config sage_codec sage_mapping sage_transport)

sage_executable(NAME sage-clip-server SOURCES clip_server_main.cc DEPS sage_clip_node)
sage_executable(NAME sage-clip SOURCES clip_tool_main.cc
  DEPS sage_clip_server_config nlohmann_json::nlohmann_json)

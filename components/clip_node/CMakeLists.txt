# sage-clip-server: the DDS adapter of the CLIP encoders (components/clip, and the
# simulation oracle of sim/oracle when the simulator is built), plus the sage-clip tool.
# sage_clip_server_config: the server's configuration and encoder factory (libtorch, and the
# simulation oracle of sim/oracle when the simulator is built): the composition of the core
# encoders with the simulator's, so it lives here, not in the core (components/clip).
sage_library(NAME sage_clip_server_config
  SOURCES server_config.cc
  DEPS sage_clip sage_clip_libtorch sage_clip_tokenizer)
if(SAGE_BUILD_SIM)
  target_link_libraries(sage_clip_server_config PUBLIC sage_sim_oracle)
  target_compile_definitions(sage_clip_server_config PUBLIC SAGE_HAVE_ORACLE=1)
endif()
sage_test(NAME clip_server_config_test
  SOURCES server_config_test.cc
  DEPS sage_clip_server_config)
sage_library(NAME sage_clip_node
  SOURCES clip_node.cc
  DEPS sage_clip_server_config sage_codec sage_mapping sage_transport)

sage_executable(NAME sage-clip-server SOURCES clip_server_main.cc DEPS sage_clip_node)
sage_executable(NAME sage-clip SOURCES clip_tool_main.cc
  DEPS sage_clip_server_config nlohmann_json::nlohmann_json)

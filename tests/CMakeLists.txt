# Multi-process tests, their tools and repository checks.
# The harness: components/process under the tests' names (tests/harness/process_group.h).
add_library(sage_testing INTERFACE)
target_link_libraries(sage_testing INTERFACE sage_process)

sage_executable(NAME sage-test-publisher SOURCES tools/test_publisher_main.cc DEPS sage_transport)
sage_executable(NAME sage-test-subscriber SOURCES tools/test_subscriber_main.cc
  DEPS sage_transport nlohmann_json::nlohmann_json)

sage_test(NAME transport_multiprocess_test
  SOURCES integration/transport_multiprocess_test.cc
  DEPS sage_testing sage_transport nlohmann_json::nlohmann_json
  LABELS integration)
add_dependencies(transport_multiprocess_test sage-test-publisher sage-test-subscriber sage-topic)

# Architecture rule: core libraries never include DDS or generated message headers, and
# core directories under components/ never include sim/ or platform/.
get_property(core_dirs GLOBAL PROPERTY SAGE_CORE_DIRS)
add_test(NAME core_libraries_have_no_dds
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lint/check_core_includes.sh ${core_dirs})
set_tests_properties(core_libraries_have_no_dds PROPERTIES LABELS lint)

# Every include points down the layers drawn in docs/architecture.md ("Layers"), and the
# check itself fails on each kind of violation it is for.
add_test(NAME includes_point_down_the_layers
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/lint/check_layers.py ${SAGE_ROOT_DIR})
add_test(NAME layer_check_detects_violations
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lint/check_layers_selftest.sh)
set_tests_properties(includes_point_down_the_layers layer_check_detects_violations
  PROPERTIES LABELS lint)

# docs/messages.md must list exactly the topic table of the code.
add_test(NAME messages_doc_matches_topic_table
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lint/check_messages_doc.sh
          $<TARGET_FILE:sage-topic> ${SAGE_ROOT_DIR}/docs/messages.md)
set_tests_properties(messages_doc_matches_topic_table PROPERTIES LABELS lint)

if(SAGE_BUILD_SIM)
  sage_test(NAME sim_eval_multiprocess_test
    SOURCES integration/sim_eval_test.cc
    DEPS sage_testing nlohmann_json::nlohmann_json
    LABELS integration)
  add_dependencies(sim_eval_multiprocess_test sage-eval sage-sim sage-scripted-planner
    sage-explorer sage-clip-server sage-detector)

  sage_test(NAME record_multiprocess_test
    SOURCES integration/record_test.cc
    DEPS sage_testing sage_record sage_mapping nlohmann_json::nlohmann_json
    LABELS integration)
  target_compile_definitions(record_multiprocess_test PRIVATE
    SAGE_MCAP_CHECK="${PROJECT_BINARY_DIR}/node/mcap_check.mjs")
  add_dependencies(record_multiprocess_test sage-record sage-replay sage-sim sage-explorer
    sage-mission)

  sage_test(NAME view_multiprocess_test
    SOURCES integration/view_test.cc
    DEPS sage_testing nlohmann_json::nlohmann_json
    LABELS integration)
  target_compile_definitions(view_multiprocess_test PRIVATE
    SAGE_NODE_TOOLS="${PROJECT_BINARY_DIR}/node")
  add_dependencies(view_multiprocess_test sage-view sage-sim sage-explorer sage-clip-server)

  sage_test(NAME explorer_multiprocess_test
    SOURCES integration/explorer_mission_test.cc
    DEPS sage_testing sage_mapping sage_sim_scene nlohmann_json::nlohmann_json
    LABELS integration)
  add_dependencies(explorer_multiprocess_test sage-explorer sage-sim sage-mission sage-topic
    sage-clip-server)
endif()

# sage-clip-server as a process (the oracle half needs the simulator).
sage_executable(NAME sage-test-clip-probe SOURCES tools/clip_probe_main.cc
  DEPS sage_transport sage_codec nlohmann_json::nlohmann_json)
if(SAGE_BUILD_SIM)
  sage_test(NAME clip_server_multiprocess_test
    SOURCES integration/clip_server_test.cc
    DEPS sage_testing nlohmann_json::nlohmann_json
    LABELS integration)
  target_compile_definitions(clip_server_multiprocess_test PRIVATE ${SAGE_CLIP_DEFS})
  add_dependencies(clip_server_multiprocess_test sage-clip-server sage-test-clip-probe sage-sim)
endif()

# sage-detector (oracle backend) in lockstep with the simulator and a scripted tour.
if(SAGE_BUILD_SIM)
  sage_test(NAME detector_multiprocess_test
    SOURCES integration/detector_test.cc
    DEPS sage_testing nlohmann_json::nlohmann_json
    LABELS integration)
  add_dependencies(detector_multiprocess_test sage-detector sage-sim sage-scripted-planner
    sage-topic)
endif()

# The VOXL 2 adapter: fake VOXL (simulator behind MPA pipes) -> bridge -> explorer.
if(SAGE_BUILD_SIM)
  sage_test(NAME voxl_bridge_multiprocess_test
    SOURCES integration/voxl_bridge_test.cc
    DEPS sage_testing nlohmann_json::nlohmann_json
    LABELS integration)
  add_dependencies(voxl_bridge_multiprocess_test sage-fake-voxl sage-voxl-bridge sage-explorer
    sage-topic)
endif()

# sage-view's core (docs/viewer.md): the Foxglove WebSocket protocol (hub, framing, client
# publish) and the console's JSON (map, pose, query requests). No DDS, no sockets.
sage_library(NAME sage_view CORE
  SOURCES foxglove_protocol.cc console.cc
  DEPS sage_mapping sage_mission sage_common nlohmann_json::nlohmann_json)
sage_test(NAME view_test SOURCES view_test.cc DEPS sage_view)

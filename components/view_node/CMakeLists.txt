# sage-view: the console and Foxglove WebSocket server's DDS adapter (components/view is its
# core). ws_server.cc is the one file that includes websocketpp (Debian libwebsocketpp-dev,
# standalone asio from libasio-dev); websocketpp 0.8 does not compile as C++20, so that file
# is C++17 and nothing of the project but ws_server.h is included there.
set(console_cc ${CMAKE_CURRENT_BINARY_DIR}/console_page.cc)
add_custom_command(
  OUTPUT ${console_cc}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.py
          ${CMAKE_CURRENT_SOURCE_DIR}/console.html ${console_cc}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/console.html ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.py
  COMMENT "embed_page.py: console.html"
  VERBATIM)
sage_library(NAME sage_ws_server SOURCES ws_server.cc DEPS Threads::Threads)
# -Wno-null-dereference: GCC 12 reports asio's own scheduler code once inlined here (not ours).
set_source_files_properties(ws_server.cc PROPERTIES COMPILE_OPTIONS "-std=c++17;-Wno-null-dereference")
sage_library(NAME sage_view_node
  SOURCES view_node.cc ${console_cc}
  DEPS sage_view sage_ws_server sage_replay_node sage_codec sage_transport)
sage_executable(NAME sage-view SOURCES view_main.cc DEPS sage_view_node)

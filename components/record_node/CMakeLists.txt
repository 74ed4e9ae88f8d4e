# sage-record: the recorder's DDS adapter (components/record is its core).
sage_library(NAME sage_record_node
  SOURCES record_node.cc
  DEPS sage_record sage_transport)
sage_executable(NAME sage-record SOURCES record_main.cc DEPS sage_record_node)
sage_library(NAME sage_replay_node
  SOURCES replay_node.cc
  DEPS sage_record_node)
sage_executable(NAME sage-replay SOURCES replay_main.cc DEPS sage_replay_node)

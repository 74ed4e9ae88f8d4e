# Transport: the only library (with component adapters) that sees DDS.
sage_library(NAME sage_transport
  SOURCES dds.cc participant.cc qos.cc topics.cc endpoint.cc waitset.cc convert.cc clock_feed.cc
    node_main.cc
  DEPS sage_msgs sage_common sage_lockstep sage_trajectory sage_clip sage_detection sage_mission
    CycloneDDS::ddsc)

sage_test(NAME transport_test
  SOURCES transport_test.cc convert_test.cc node_main_test.cc
  DEPS sage_transport)


# sage_detection: closed-set instance detections (types, mask codec, FTU's filters, the
# Detector interface). Core, no DDS; the simulation oracle backend is sim/oracle.
sage_library(NAME sage_detection CORE
  SOURCES detection.cc detection_config.cc
  DEPS sage_common)

sage_test(NAME detection_test
  SOURCES detection_test.cc
  DEPS sage_detection)

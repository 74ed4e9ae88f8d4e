# sage-detector: the DDS adapter of the detectors (components/detection's interface; the
# simulation oracle of sim/oracle). sage_detector_config composes the backends, so it lives
# here, not in the core. Built with the simulator (the oracle is its only backend).
sage_library(NAME sage_detector_config
  SOURCES detector_config.cc
  DEPS sage_detection sage_clip sage_sim_oracle)
target_compile_definitions(sage_detector_config PUBLIC SAGE_HAVE_ORACLE=1)
sage_test(NAME detector_config_test
  SOURCES detector_config_test.cc
  DEPS sage_detector_config)
sage_library(NAME sage_detector_node
  SOURCES detector_node.cc
  DEPS sage_detector_config sage_mapping sage_transport)
sage_executable(NAME sage-detector SOURCES detector_main.cc DEPS sage_detector_node)

# sage_sim_oracle: the simulation oracle CLIP encoder (SIMULATED perception from instance
# ids + ground truth; implements clip::Encoder).
# The oracle detector (SIMULATED perception from instance ids + ground truth; implements
# detection::Detector) is in the same library.
sage_library(NAME sage_sim_oracle CORE
  SOURCES oracle_encoder.cc oracle_detector.cc
  DEPS sage_clip sage_detection sage_sim_scene sage_common Eigen3::Eigen)

sage_test(NAME sim_oracle_test
  SOURCES oracle_encoder_test.cc oracle_detector_test.cc
  DEPS sage_sim_oracle)

# sage_codec: JPEG / PNG colour images <-> common::Image (OpenCV imgcodecs); core, no DDS.
include(SageOpenCV)
sage_library(NAME sage_codec CORE
  SOURCES image_codec.cc
  DEPS sage_common sage::opencv_imgcodecs)

sage_test(NAME codec_test
  SOURCES image_codec_test.cc
  DEPS sage_codec)

# Recording and replay (docs/recording.md):
#   sage_record  MCAP writer and reader, the recorder's core (no DDS; zstd from libzstd-dev)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
sage_library(NAME sage_record CORE
  SOURCES mcap.cc recorder.cc replay.cc
  DEPS sage_common PkgConfig::ZSTD ZLIB::ZLIB)
sage_test(NAME record_test SOURCES mcap_test.cc recorder_test.cc replay_test.cc DEPS sage_record)
# Foxglove's @mcap/core reads our files (./sage setup installs it into build/node).
target_compile_definitions(record_test PRIVATE
  SAGE_MCAP_CHECK="${PROJECT_BINARY_DIR}/node/mcap_check.mjs")

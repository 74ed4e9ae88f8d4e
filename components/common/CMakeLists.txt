# sage_common: the core library every component uses (no DDS).
sage_library(NAME sage_common CORE
  SOURCES
    bench_report.cc
    bytes.cc
    clock.cc
    config.cc
    frames.cc
    geometry.cc
    image.cc
    log.cc
    stop_signal.cc
    tool_main.cc
    time.cc
  DEPS
    Eigen3::Eigen
    yaml-cpp
    spdlog::spdlog
    nlohmann_json::nlohmann_json
    Threads::Threads)

sage_test(NAME common_test
  SOURCES
    args_test.cc
    bench_report_test.cc
    bytes_test.cc
    clock_test.cc
    config_test.cc
    frames_test.cc
    geometry_test.cc
    image_test.cc
    log_test.cc
    result_test.cc
    stop_signal_test.cc
    tool_main_test.cc
    time_test.cc
  DEPS sage_common)

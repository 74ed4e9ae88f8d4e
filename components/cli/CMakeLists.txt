# Command-line tools (adapters: they may use DDS).
sage_executable(NAME sage-topic SOURCES topic_main.cc DEPS sage_transport)

# sage_process: process groups on a private DDS domain + tag (no DDS include: the domain and
# tag reach the children through SAGE_DDS_* variables). Used by sage-eval, the transport
# bench and, as sage_testing, the multi-process tests.
sage_library(NAME sage_process SOURCES process_group.cc DEPS Threads::Threads)
target_compile_definitions(sage_process PRIVATE
  SAGE_SOURCE_DIR="${SAGE_ROOT_DIR}" SAGE_BINARY_DIR="${PROJECT_BINARY_DIR}")

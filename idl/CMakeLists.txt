# sage_msgs: the IDL message set -> one static (PIC) library with idlc's C types and
# topic descriptors plus generated C++ reflection (traits, visitor, JSON/text printers).
#
# Consumers link `sage_msgs` and include the generated headers by family:
#   #include "sage_msgs/sensor_msgs.h"   // idlc C types, e.g. sensor_msgs_msg_dds__Image_
#   #include "sage_msgs/traits.h"        // sage::msgs::MsgTraits<T>
#   #include "sage_msgs/printers.h"      // sage::msgs::to_json / to_text
# Everything generated lives in ${CMAKE_CURRENT_BINARY_DIR}/gen/sage_msgs, never in the tree.

if(NOT TARGET CycloneDDS::ddsc)
  find_package(CycloneDDS REQUIRED)
endif()
if(NOT Python3_EXECUTABLE)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
endif()
# idlc ships in the Debian package cyclonedds-tools.
find_program(SAGE_IDLC_EXECUTABLE idlc REQUIRED)

# One file per message family; order does not matter (each file #includes what it uses).
set(SAGE_IDL_FAMILIES
  builtin_interfaces
  std_msgs
  geometry_msgs
  sensor_msgs
  nav_msgs
  rosgraph_msgs
  visualization_msgs
  octomap_msgs
  sage_msgs)

set(gen_root ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(gen_dir ${gen_root}/sage_msgs)
set(gen_reflection ${CMAKE_CURRENT_SOURCE_DIR}/../tools/idl/gen_reflection.py)
file(MAKE_DIRECTORY ${gen_dir})

set(idl_files "")
foreach(family IN LISTS SAGE_IDL_FAMILIES)
  list(APPEND idl_files ${CMAKE_CURRENT_SOURCE_DIR}/${family}.idl)
endforeach()

set(gen_c_sources "")
set(gen_headers "")
foreach(family IN LISTS SAGE_IDL_FAMILIES)
  # Every IDL file is a dependency: a family's output changes when an included one does.
  add_custom_command(
    OUTPUT ${gen_dir}/${family}.c ${gen_dir}/${family}.h
    COMMAND ${SAGE_IDLC_EXECUTABLE} -x final -I ${CMAKE_CURRENT_SOURCE_DIR} -o ${gen_dir}
            ${CMAKE_CURRENT_SOURCE_DIR}/${family}.idl
    DEPENDS ${idl_files} ${SAGE_IDLC_EXECUTABLE}
    COMMENT "idlc ${family}.idl"
    VERBATIM)
  list(APPEND gen_c_sources ${gen_dir}/${family}.c)
  list(APPEND gen_headers ${gen_dir}/${family}.h)
endforeach()

add_custom_command(
  OUTPUT ${gen_dir}/traits.h ${gen_dir}/reflection.h ${gen_dir}/reflection.cc
  COMMAND ${Python3_EXECUTABLE} ${gen_reflection} --out-dir ${gen_dir} --header-prefix sage_msgs
          -I ${CMAKE_CURRENT_SOURCE_DIR} ${idl_files}
  DEPENDS ${gen_reflection} ${idl_files}
  COMMENT "gen_reflection.py: traits.h, reflection.h, reflection.cc"
  VERBATIM)

# Hand-written printer header, published under the same include prefix.
configure_file(printers.h ${gen_dir}/printers.h COPYONLY)

add_library(sage_msgs STATIC
  ${gen_c_sources}
  ${gen_headers}
  ${gen_dir}/traits.h
  ${gen_dir}/reflection.h
  ${gen_dir}/reflection.cc
  ${gen_dir}/printers.h
  printers.cc)
set_target_properties(sage_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(sage_msgs PUBLIC ${gen_root})
target_link_libraries(sage_msgs PUBLIC CycloneDDS::ddsc)
# Project warnings (and -Werror) apply to C++ only: idlc's C output is not ours to fix.
sage_target_defaults(sage_msgs)

sage_test(NAME msgs_reflection_test SOURCES reflection_test.cc
          DEPS sage_msgs nlohmann_json::nlohmann_json)
# The generator's own parser tests (stdlib unittest; -B: no __pycache__ in the source tree).
add_test(NAME msgs_gen_reflection_test
         COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/../tools/idl/gen_reflection_test.py)
set_tests_properties(msgs_gen_reflection_test PROPERTIES LABELS unit TIMEOUT 60)

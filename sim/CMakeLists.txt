# The simulator: scenes, rendering (Embree), vehicle, evaluator, sim process.
find_package(embree 3 REQUIRED)
find_package(PNG REQUIRED)
foreach(part scene oracle render vehicle eval core node)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

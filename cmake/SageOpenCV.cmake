# OpenCV from Debian's per-module packages (libopencv-{core,imgproc,imgcodecs}-dev).
# Those packages ship headers and libraries but not OpenCVConfig.cmake (only the large
# libopencv-dev meta-package does, with VTK and Qt behind it), so the imported targets
# are made here: sage::opencv_core, sage::opencv_imgproc, sage::opencv_imgcodecs.
if(TARGET sage::opencv_core)
  return()
endif()
find_path(SAGE_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs)
  find_library(SAGE_OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(sage::opencv_${module} UNKNOWN IMPORTED)
  set_target_properties(sage::opencv_${module} PROPERTIES
    IMPORTED_LOCATION "${SAGE_OPENCV_${module}_LIBRARY}"
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${SAGE_OPENCV_INCLUDE_DIR}"
    INTERFACE_INCLUDE_DIRECTORIES "${SAGE_OPENCV_INCLUDE_DIR}")
endforeach()
set_property(TARGET sage::opencv_imgproc PROPERTY INTERFACE_LINK_LIBRARIES sage::opencv_core)
set_property(TARGET sage::opencv_imgcodecs PROPERTY INTERFACE_LINK_LIBRARIES
  sage::opencv_imgproc sage::opencv_core)

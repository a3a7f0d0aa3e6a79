# OpenCV for the optional SIFT feature policy (sylva::opencv, include/sylva/sfm/features_opencv.hpp).
# Debian's libopencv-features2d-dev + libopencv-imgcodecs-dev ship neither
# OpenCVConfig.cmake nor opencv4.pc for this subset, so the headers and the four
# libraries (core, imgproc, imgcodecs, features2d; SIFT is cv::SIFT in features2d since
# OpenCV 4.4) are found directly. A full OpenCV install with a CMake config is used
# when one exists. Result: the INTERFACE IMPORTED target sylva_opencv_imported, and
# SYLVA_OPENCV_FOUND. sylvaConfig.cmake.in re-creates the target the same way.
option(SYLVA_WITH_OPENCV "Build the sylva::opencv component (SIFT features for sylva-sfm --images) when OpenCV is found" ON)
set(SYLVA_OPENCV_FOUND OFF)
if(SYLVA_WITH_OPENCV AND NOT TARGET sylva_opencv_imported)
  find_package(OpenCV 4.4 QUIET COMPONENTS core imgproc imgcodecs features2d)
  if(OpenCV_FOUND)
    add_library(sylva_opencv_imported INTERFACE IMPORTED)
    set_target_properties(sylva_opencv_imported PROPERTIES
      INTERFACE_LINK_LIBRARIES "${OpenCV_LIBS}"
      INTERFACE_INCLUDE_DIRECTORIES "${OpenCV_INCLUDE_DIRS}")
  else()
    find_path(SYLVA_OPENCV_INCLUDE_DIR opencv2/features2d.hpp PATH_SUFFIXES opencv4)
    set(_sylva_cv_libs "")
    set(_sylva_cv_ok ON)
    foreach(_m core imgproc imgcodecs features2d)
      find_library(SYLVA_OPENCV_${_m}_LIBRARY opencv_${_m})
      if(SYLVA_OPENCV_${_m}_LIBRARY)
        list(APPEND _sylva_cv_libs "${SYLVA_OPENCV_${_m}_LIBRARY}")
      else()
        set(_sylva_cv_ok OFF)
      endif()
    endforeach()
    if(SYLVA_OPENCV_INCLUDE_DIR AND _sylva_cv_ok)
      add_library(sylva_opencv_imported INTERFACE IMPORTED)
      set_target_properties(sylva_opencv_imported PROPERTIES
        INTERFACE_LINK_LIBRARIES "${_sylva_cv_libs}"
        INTERFACE_INCLUDE_DIRECTORIES "${SYLVA_OPENCV_INCLUDE_DIR}")
    endif()
  endif()
endif()
if(TARGET sylva_opencv_imported)
  set(SYLVA_OPENCV_FOUND ON)
endif()

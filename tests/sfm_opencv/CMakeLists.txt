# SIFT feature policy tests (include/sylva/sfm/features_opencv.hpp): need OpenCV
# (sylva::opencv) and, for the reconstruction of the real photos, Ceres (sylva::ba).
if(TARGET sylva::opencv AND TARGET sylva::ba)
  sylva_add_test_module(sfm_opencv LIBS sylva::opencv sylva::ba)
else()
  message(STATUS "sfm_opencv tests skipped: OpenCV (sylva::opencv) or Ceres (sylva::ba) missing")
endif()

# Component targets. Each is an INTERFACE library that links sylva::sylva plus one
# optional dependency; it is created only where that dependency was found, and the
# variable SYLVA_HAVE_<COMP> tells tests and tools whether it exists.
set(SYLVA_COMPONENTS_BUILT "")

function(_sylva_component name)
  add_library(sylva_${name} INTERFACE)
  add_library(sylva::${name} ALIAS sylva_${name})
  set_target_properties(sylva_${name} PROPERTIES EXPORT_NAME ${name})
  target_link_libraries(sylva_${name} INTERFACE sylva ${ARGN})
  set(SYLVA_COMPONENTS_BUILT ${SYLVA_COMPONENTS_BUILT} ${name} PARENT_SCOPE)
endfunction()

if(Ceres_FOUND)
  _sylva_component(ba Ceres::ceres)
  if(pugixml_FOUND)
    target_link_libraries(sylva_ba INTERFACE pugixml::pugixml)
    target_compile_definitions(sylva_ba INTERFACE SYLVA_HAVE_PUGIXML=1)
  endif()
endif()
if(GeographicLib_FOUND)
  _sylva_component(geo GeographicLib::GeographicLib)
endif()
if(LIBSVM_INCLUDE_DIR AND LIBSVM_LIBRARY)
  if(NOT TARGET sylva_libsvm_imported)
    add_library(sylva_libsvm_imported UNKNOWN IMPORTED)
    set_target_properties(sylva_libsvm_imported PROPERTIES
      IMPORTED_LOCATION "${LIBSVM_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${LIBSVM_INCLUDE_DIR}")
  endif()
  _sylva_component(classify sylva_libsvm_imported)
endif()
if(CGAL_FOUND)
  # CGAL's Triangulation_2, Point_set_processing_3 and AABB_tree are GPL-3.0-or-later:
  # a program linking sylva::cgal is bound by the GPL.
  _sylva_component(cgal CGAL::CGAL)
endif()
if(SYLVA_OPENCV_FOUND)
  # SIFT features for sfm (include/sylva/sfm/features_opencv.hpp); OpenCV is Apache-2.0.
  _sylva_component(opencv sylva_opencv_imported)
endif()
foreach(c ba geo classify cgal opencv)
  if(TARGET sylva_${c})
    set(SYLVA_HAVE_${c} ON)
  else()
    set(SYLVA_HAVE_${c} OFF)
  endif()
endforeach()
message(STATUS "sylva components: ${SYLVA_COMPONENTS_BUILT}")

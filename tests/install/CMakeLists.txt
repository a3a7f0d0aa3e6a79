# Installs sylva into a scratch prefix and builds a tiny consumer project against it
# with find_package(sylva REQUIRED COMPONENTS ...): proves the package config works.
set(_components "")
foreach(c ba geo classify cgal)
  if(SYLVA_HAVE_${c})
    list(APPEND _components ${c})
  endif()
endforeach()
string(REPLACE ";" "," _components_csv "${_components}")
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSYLVA_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DCOMPONENTS=${_components_csv}
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_and_consume.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600 LABELS install)

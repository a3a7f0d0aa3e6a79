# filter tests: tin_densify needs CGAL (sylva::cgal, GPL-3.0-or-later packages).
if(TARGET sylva::cgal)
  sylva_add_test_module(filter LIBS sylva::cgal)
else()
  message(STATUS "filter tests skipped: CGAL missing (libcgal-dev)")
endif()

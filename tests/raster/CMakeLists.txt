# raster tests: DTM and the pit-free CHM need CGAL (sylva::cgal); the rest does not.
if(TARGET sylva::cgal)
  sylva_add_test_module(raster LIBS sylva::cgal)
  target_compile_definitions(test_raster PRIVATE SYLVA_TEST_HAVE_CGAL=1)
else()
  message(STATUS "raster: DTM / pit-free CHM tests skipped: CGAL missing")
  sylva_add_test_module(raster)
endif()

# compare tests: everything but the global mesh runs without CGAL; test_mesh.cpp is
# compiled in only when sylva::cgal exists.
if(TARGET sylva::cgal)
  sylva_add_test_module(compare LIBS sylva::cgal)
  target_compile_definitions(test_compare PRIVATE SYLVA_TEST_HAVE_CGAL=1)
else()
  message(STATUS "compare: mesh tests skipped: CGAL missing")
  sylva_add_test_module(compare)
endif()

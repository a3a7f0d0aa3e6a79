# Bundle-adjustment tests need Ceres (the sylva::ba component).
if(TARGET sylva::ba)
  sylva_add_test_module(ba LIBS sylva::ba)
else()
  message(STATUS "ba tests skipped: Ceres (sylva::ba) missing")
endif()

# Classification tests need libsvm (the sylva::classify component).
if(TARGET sylva::classify)
  sylva_add_test_module(classify LIBS sylva::classify)
else()
  message(STATUS "classify tests skipped: libsvm (sylva::classify) missing")
endif()

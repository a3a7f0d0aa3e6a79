# geo tests need the sylva::geo component (GeographicLib, Debian libgeographiclib-dev).
if(TARGET sylva::geo)
  sylva_add_test_module(geo LIBS sylva::geo)
else()
  message(STATUS "geo tests skipped: GeographicLib missing")
endif()

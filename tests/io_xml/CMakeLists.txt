# BlocksExchange reader tests: need pugixml, which comes with the sylva::ba component.
if(TARGET sylva::ba AND TARGET pugixml::pugixml)
  sylva_add_test_module(io_xml LIBS sylva::ba)
else()
  message(STATUS "io_xml tests skipped: pugixml/Ceres missing")
endif()

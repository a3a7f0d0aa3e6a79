# Structure-from-motion tests: the incremental reconstruction and the resection
# refinement use Ceres (sylva::ba), so the whole module needs that component.
if(TARGET sylva::ba)
  sylva_add_test_module(sfm LIBS sylva::ba)
else()
  message(STATUS "sfm tests skipped: Ceres (sylva::ba) missing")
endif()

# Lie-group tests. With Ceres (sylva::ba) the SO(3)/SE(3) templates are also
# instantiated with ceres::Jet and their derivatives checked; without it those cases
# are left out (the rest still runs).
if(TARGET sylva::ba)
  sylva_add_test_module(lie LIBS sylva::ba)
  target_compile_definitions(test_lie PRIVATE SYLVA_TEST_HAVE_CERES=1)
else()
  message(STATUS "lie: ceres::Jet instantiation tests skipped (Ceres missing)")
  sylva_add_test_module(lie)
endif()

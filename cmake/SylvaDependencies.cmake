# Required dependencies of sylva::sylva (Debian: libeigen3-dev, libnanoflann-dev).
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann 1.4 REQUIRED)

# Optional component dependencies; each component target exists only when found.
find_package(Ceres QUIET)                       # libceres-dev        -> sylva::ba
find_package(GeographicLib QUIET)               # libgeographiclib-dev -> sylva::geo
find_package(CGAL QUIET)                        # libcgal-dev          -> sylva::cgal
find_package(pugixml QUIET)                     # libpugixml-dev      (BlocksExchange XML, in sylva::ba)
find_path(LIBSVM_INCLUDE_DIR libsvm/svm.h)      # libsvm-dev           -> sylva::classify
find_library(LIBSVM_LIBRARY svm)
include(SylvaOpenCV)                           # libopencv-features2d-dev, libopencv-imgcodecs-dev -> sylva::opencv

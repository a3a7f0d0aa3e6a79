# Tests: one doctest executable per module directory tests/<module>/ from its
# test_*.cpp files. A directory with its own CMakeLists.txt (modules that need an
# optional component) calls sylva_add_test_module itself and skips, with a message,
# when the component is absent.
set(SYLVA_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared real test datasets (../shared/data beside the checkout)")
set(SYLVA_TEST_TMP "${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY "${SYLVA_TEST_TMP}")

find_package(doctest REQUIRED)

add_library(sylva_doctest_main OBJECT test_main.cpp)
target_link_libraries(sylva_doctest_main PUBLIC doctest::doctest)
sylva_private_options(sylva_doctest_main)

# sylva_add_test_module(<module> [LIBS targets...] [TIMEOUT s] [LABELS ...] [DIR dir])
function(sylva_add_test_module module)
  cmake_parse_arguments(ARG "" "TIMEOUT;DIR" "LIBS;LABELS" ${ARGN})
  if(NOT ARG_DIR)
    set(ARG_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  file(GLOB sources CONFIGURE_DEPENDS "${ARG_DIR}/test_*.cpp")
  if(NOT sources)
    return()
  endif()
  set(exe test_${module})
  add_executable(${exe} ${sources} $<TARGET_OBJECTS:sylva_doctest_main>)
  target_link_libraries(${exe} PRIVATE sylva::sylva doctest::doctest ${ARG_LIBS})
  target_include_directories(${exe} PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  target_compile_definitions(${exe} PRIVATE
    SYLVA_DATA_DIR="${SYLVA_DATA_DIR}"
    SYLVA_TEST_TMP="${SYLVA_TEST_TMP}"
    SYLVA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SYLVA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  sylva_private_options(${exe})
  add_test(NAME ${module} COMMAND ${exe})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set_tests_properties(${module} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${module};${ARG_LABELS}")
endfunction()

file(GLOB children RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/*")
list(SORT children)
foreach(child ${children})
  if(IS_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/${child}" AND NOT child MATCHES "^(bench|fuzz|data|support)$")
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt")
      add_subdirectory(${child})
    else()
      # plain module: its tests need only sylva::sylva
      sylva_add_test_module(${child} DIR "${CMAKE_CURRENT_SOURCE_DIR}/${child}")
    endif()
  endif()
endforeach()

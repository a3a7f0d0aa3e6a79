# cmake -P script: configure sylva (library only), install it to WORK_DIR/prefix,
# then configure, build and run the consumer project against that prefix.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
run(${CMAKE_COMMAND} -S ${SYLVA_SOURCE_DIR} -B ${WORK_DIR}/sylva-build -G ${GENERATOR}
    -DSYLVA_BUILD_TESTS=OFF -DSYLVA_BUILD_TOOLS=OFF -DSYLVA_BUILD_EXAMPLES=OFF
    -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${WORK_DIR}/sylva-build)
if(NOT EXISTS ${WORK_DIR}/prefix/include/sylva/sylva.hpp)
  message(FATAL_ERROR "install tree lacks include/sylva/sylva.hpp")
endif()
string(REPLACE "," ";" comps "${COMPONENTS}")
run(${CMAKE_COMMAND} -S ${SYLVA_SOURCE_DIR}/tests/install/consumer -B ${WORK_DIR}/consumer-build -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix "-DSYLVA_COMPONENTS=${COMPONENTS}")
run(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer-build)
execute_process(COMMAND ${WORK_DIR}/consumer-build/consumer RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "centroid 1 2 3")
  message(FATAL_ERROR "consumer ran with rc=${rc}, output: ${out}")
endif()
# A component that does not exist must be named in the error.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SYLVA_SOURCE_DIR}/tests/install/consumer -B ${WORK_DIR}/consumer-bad
    -G ${GENERATOR} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DSYLVA_COMPONENTS=nosuchcomponent
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "nosuchcomponent")
  message(FATAL_ERROR "a missing component was not reported: rc=${rc}\n${err}")
endif()
message(STATUS "install + consumer OK (components: ${COMPONENTS})")

# End-to-end tests of the command tools: tests/tools/test_<tool>.cpp run the built
# tools (SYLVA_TOOLS_DIR) and check outputs and exit codes.
if(NOT SYLVA_BUILD_TOOLS)
  message(STATUS "tool tests skipped: SYLVA_BUILD_TOOLS is OFF")
  return()
endif()
sylva_add_test_module(tools LIBS ${SYLVA_TOOL_TEST_LIBS})
if(TARGET test_tools)
  target_compile_definitions(test_tools PRIVATE SYLVA_TOOLS_DIR="${PROJECT_BINARY_DIR}/tools")
  # build every tool before the tool tests
  get_property(_tools DIRECTORY ${PROJECT_SOURCE_DIR}/tools PROPERTY BUILDSYSTEM_TARGETS)
  if(_tools)
    add_dependencies(test_tools ${_tools})
  endif()
endif()

# Graph tests. igraph (libigraph-dev) is a TEST-ONLY peer: when found, the maximal
# cliques and clique numbers are compared with igraph_maximal_cliques /
# igraph_clique_number; without it those comparisons are skipped with a message.
find_package(igraph QUIET)
if(TARGET igraph::igraph)
  # Debian's libigraph-dev 0.10 exports link dependencies (libarpack.so, libglpk.so,
  # libplfit.so) whose -dev packages it does not pull in; libigraph.so already links
  # them itself, so drop the ones that are not on disk.
  get_target_property(_igraph_libs igraph::igraph INTERFACE_LINK_LIBRARIES)
  if(_igraph_libs)
    set(_kept "")
    foreach(l ${_igraph_libs})
      if(NOT IS_ABSOLUTE "${l}" OR EXISTS "${l}")
        list(APPEND _kept "${l}")
      endif()
    endforeach()
    set_target_properties(igraph::igraph PROPERTIES INTERFACE_LINK_LIBRARIES "${_kept}")
  endif()
  sylva_add_test_module(graph LIBS igraph::igraph)
  target_compile_definitions(test_graph PRIVATE SYLVA_TEST_HAVE_IGRAPH=1)
else()
  message(STATUS "graph: igraph comparisons skipped (libigraph-dev not found)")
  sylva_add_test_module(graph)
endif()

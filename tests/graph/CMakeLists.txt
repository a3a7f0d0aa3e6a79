# Graph tests. igraph (libigraph-dev) is a TEST-ONLY peer: when found, the maximal
# cliques and clique numbers are compared with igraph_maximal_cliques /
# igraph_clique_number; without it those comparisons are skipped with a message.
include(SylvaIgraph)
sylva_find_igraph()
if(TARGET igraph::igraph)
  sylva_add_test_module(graph LIBS igraph::igraph)
  target_compile_definitions(test_graph PRIVATE SYLVA_TEST_HAVE_IGRAPH=1)
else()
  message(STATUS "graph: igraph comparisons skipped (libigraph-dev not found)")
  sylva_add_test_module(graph)
endif()

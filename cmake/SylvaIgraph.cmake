# igraph (libigraph-dev) is a TEST/BENCH-ONLY peer. sylva_find_igraph() finds it in the
# calling directory and repairs Debian's libigraph-dev 0.10 export: it lists link
# dependencies (libarpack.so, libglpk.so, libplfit.so) whose -dev packages it does not
# pull in; libigraph.so already links them itself, so the ones not on disk are dropped.
macro(sylva_find_igraph)
  find_package(igraph QUIET)
  if(TARGET igraph::igraph)
    get_target_property(_sylva_igraph_libs igraph::igraph INTERFACE_LINK_LIBRARIES)
    if(_sylva_igraph_libs)
      set(_sylva_igraph_kept "")
      foreach(l ${_sylva_igraph_libs})
        if(NOT IS_ABSOLUTE "${l}" OR EXISTS "${l}")
          list(APPEND _sylva_igraph_kept "${l}")
        endif()
      endforeach()
      set_target_properties(igraph::igraph PROPERTIES INTERFACE_LINK_LIBRARIES "${_sylva_igraph_kept}")
    endif()
  endif()
endmacro()

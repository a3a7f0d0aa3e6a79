include(CMakePackageConfigHelpers)
install(DIRECTORY include/sylva DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(_sylva_targets sylva)
foreach(c ${SYLVA_COMPONENTS_BUILT})
  list(APPEND _sylva_targets sylva_${c})
endforeach()
if(TARGET sylva_libsvm_imported)
  # the imported libsvm target is re-created by the package config
endif()
install(TARGETS ${_sylva_targets} EXPORT sylvaTargets)
install(EXPORT sylvaTargets NAMESPACE sylva:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sylva)
configure_package_config_file(cmake/sylvaConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sylvaConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sylva)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sylvaConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sylvaConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sylvaConfigVersion.cmake
              cmake/FindGeographicLib.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sylva)
install(FILES LICENSE README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/sylva OPTIONAL)

# `cmake --install` puts the hopnav executable, every module's headers and static library, and a
# CMake package in the prefix, so that another project can
#   find_package(hopnav REQUIRED)
#   target_link_libraries(app PRIVATE hopnav::rl)
# The libraries are static: their private dependencies (Embree, CGAL, PCL, assimp, HDF5, ...)
# are link-only entries of the exported targets, found again by hopnavConfig.cmake.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Every module added by hopnav_add_module (cmake/HopnavModule.cmake), in dependency order.
get_property(hopnav_modules GLOBAL PROPERTY HOPNAV_MODULES)
set(hopnav_module_targets)
foreach(m ${hopnav_modules})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${m}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  list(APPEND hopnav_module_targets hopnav_${m})
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/generated/include/hopnav/core/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hopnav/core)
install(TARGETS hopnav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The helper INTERFACE targets the libraries link privately travel in the same export set.
install(TARGETS ${hopnav_module_targets}
                hopnav_warnings hopnav_mesh_cgal hopnav_pcl hopnav_hdf5 hopnav_stb
        EXPORT hopnavTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(hopnav_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/hopnav)
install(EXPORT hopnavTargets NAMESPACE hopnav:: DESTINATION ${hopnav_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hopnavConfig.cmake.in ${PROJECT_BINARY_DIR}/hopnavConfig.cmake
  INSTALL_DESTINATION ${hopnav_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hopnavConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hopnavConfig.cmake ${PROJECT_BINARY_DIR}/hopnavConfigVersion.cmake DESTINATION ${hopnav_cmake_dir})

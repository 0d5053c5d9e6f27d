# hopnav_add_module(NAME SOURCES src... [PUBLIC deps...] [PRIVATE deps...])
#
# One hopnav library: the STATIC target hopnav_NAME with its alias hopnav::NAME, headers under
# NAME/include/hopnav/NAME/ (installed), the project's warnings, and the export name NAME in the
# installed package. Modules are recorded in the global property HOPNAV_MODULES, in the order
# they are added (which is the dependency order), for cmake/HopnavInstall.cmake.
function(hopnav_add_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;PUBLIC;PRIVATE")
  if(arg_UNPARSED_ARGUMENTS OR NOT arg_SOURCES)
    message(FATAL_ERROR "hopnav_add_module(${name}): SOURCES required; unknown arguments: ${arg_UNPARSED_ARGUMENTS}")
  endif()
  set(target hopnav_${name})
  add_library(${target} STATIC ${arg_SOURCES})
  add_library(hopnav::${name} ALIAS ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(${target} PUBLIC ${arg_PUBLIC} PRIVATE hopnav_warnings ${arg_PRIVATE})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY HOPNAV_MODULES ${name})
endfunction()

# Warnings for hopnav's own code, as an INTERFACE target every hopnav target links privately.
add_library(hopnav_warnings INTERFACE)
target_compile_options(hopnav_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wimplicit-fallthrough>)
if(HOPNAV_WERROR)
  target_compile_options(hopnav_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-Werror>)
endif()


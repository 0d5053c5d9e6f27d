# three.js for the value-map page (web_page.cpp), vendored at build time from Debian's
# libjs-three (r111: three.min.js and the non-module OrbitControls) into a generated source.
find_file(HOPNAV_THREE_JS three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
find_file(HOPNAV_THREE_ORBIT OrbitControls.js PATHS /usr/share/javascript/three/examples/js/controls NO_DEFAULT_PATH)
if(NOT HOPNAV_THREE_JS OR NOT HOPNAV_THREE_ORBIT)
  message(FATAL_ERROR "three.js not found (Debian package libjs-three; scripts/install_deps.sh installs it)")
endif()
set(hopnav_web_assets ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(OUTPUT ${hopnav_web_assets}
  COMMAND ${CMAKE_COMMAND} -DOUT=${hopnav_web_assets} -DNAME=three_js "-DINPUTS=${HOPNAV_THREE_JS}\;${HOPNAV_THREE_ORBIT}"
          -P ${PROJECT_SOURCE_DIR}/cmake/HopnavEmbedText.cmake
  DEPENDS ${HOPNAV_THREE_JS} ${HOPNAV_THREE_ORBIT} ${PROJECT_SOURCE_DIR}/cmake/HopnavEmbedText.cmake
  COMMENT "Embedding three.js for the value-map page")

hopnav_add_module(viz
  SOURCES
    src/colormap.cpp
    src/image.cpp
    src/render.cpp
    src/web_page.cpp
    ${hopnav_web_assets}
  PUBLIC hopnav::raycast hopnav::mesh
  PRIVATE TBB::tbb fmt::fmt hopnav_stb nlohmann_json::nlohmann_json)

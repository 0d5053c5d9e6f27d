hopnav_add_module(raycast
  SOURCES
    src/clearance_grid.cpp
    src/colormap.cpp
    src/image.cpp
    src/render.cpp
    src/scene.cpp
  PUBLIC hopnav::mesh
  PRIVATE embree TBB::tbb fmt::fmt hopnav_stb)

hopnav_add_module(viz
  SOURCES
    src/colormap.cpp
    src/image.cpp
    src/render.cpp
  PUBLIC hopnav::raycast hopnav::mesh
  PRIVATE TBB::tbb fmt::fmt hopnav_stb)

hopnav_add_module(raycast
  SOURCES
    src/clearance_grid.cpp
    src/scene.cpp
  PUBLIC hopnav::mesh
  PRIVATE embree TBB::tbb)

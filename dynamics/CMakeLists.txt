hopnav_add_module(dynamics
  SOURCES
    src/cached_field.cpp
    src/cached_field_io.cpp
    src/exterior_expansion.cpp
    src/gravity_field.cpp
    src/gravity_kernel.cpp
    src/gravity_mesh.cpp
    src/hop.cpp
    src/gravity_kernel_avx2.cpp
    src/gravity_kernel_avx512.cpp
    src/polyhedral_gravity.cpp
    src/propagate.cpp
  PUBLIC hopnav::raycast hopnav::mesh
  PRIVATE TBB::tbb mvec)
# Only the vectorized kernels are compiled for AVX2/FMA and AVX-512F; it is chosen at run time (see
# PolyhedralGravity::kernel_name), so the library still runs on any x86-64.
set_source_files_properties(src/gravity_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
set_source_files_properties(src/gravity_kernel_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma")

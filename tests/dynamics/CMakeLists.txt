add_executable(dynamics_tests
  test_cached_field.cpp
  test_hop.cpp
  test_polyhedral_gravity.cpp
  test_propagate.cpp)
target_link_libraries(dynamics_tests PRIVATE hopnav::dynamics hopnav_test_support TBB::tbb)
# One process for the whole binary: the q32 Itokawa cached field (about 40 s to build) is shared
# by the cached-field and hop tests (itokawa_q32.hpp).
add_test(NAME dynamics_tests COMMAND dynamics_tests)
set_tests_properties(dynamics_tests PROPERTIES LABELS dynamics)
# The portable and AVX2 kernels too (the widest the CPU has runs by default).
add_test(NAME dynamics_scalar_kernel
  COMMAND dynamics_tests --gtest_filter=PolyhedralGravity.*:Propagate.ErosOracleWithinOneMetreAndJacobiConserved)
set_tests_properties(dynamics_scalar_kernel PROPERTIES ENVIRONMENT HOPNAV_SCALAR_KERNEL=1 LABELS dynamics)
add_test(NAME dynamics_avx2_kernel
  COMMAND dynamics_tests --gtest_filter=PolyhedralGravity.*:Propagate.ErosOracleWithinOneMetreAndJacobiConserved)
set_tests_properties(dynamics_avx2_kernel PROPERTIES ENVIRONMENT HOPNAV_KERNEL=avx2 LABELS dynamics)

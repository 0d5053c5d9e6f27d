add_executable(dynamics_tests
  test_cached_field.cpp
  test_contact.cpp
  test_fixture.cpp
  test_hop.cpp
  test_polyhedral_gravity.cpp
  test_propagate.cpp)
target_link_libraries(dynamics_tests PRIVATE hopnav::dynamics hopnav_test_support TBB::tbb)
# One CTest test per test, so that they run in parallel and each failure is seen. The q32 Itokawa
# cached field (33.4 s to build, docs/performance.md) is built once by the fixture test and shared through a file
# (itokawa_q32.hpp).
set(q32_field ${CMAKE_CURRENT_BINARY_DIR}/itokawa_q32_field.h5)
add_test(NAME dynamics_q32_field COMMAND dynamics_tests --gtest_filter=Fixture.*)
add_test(NAME dynamics_q32_field_cleanup COMMAND ${CMAKE_COMMAND} -E rm -f ${q32_field})
set_tests_properties(dynamics_q32_field PROPERTIES FIXTURES_SETUP q32 LABELS dynamics
  ENVIRONMENT "HOPNAV_TEST_Q32_FIELD=${q32_field};HOPNAV_TEST_Q32_WRITE=1")
set_tests_properties(dynamics_q32_field_cleanup PROPERTIES FIXTURES_CLEANUP q32 LABELS dynamics)
# Only the tests of the q32 field wait for it; the rest start at once.
set(q32_tests "ItokawaField.*:Hop.BitIdenticalWithOneAndTwoThreads:Hop.FreeFlightConservesTheJacobiIntegral:Hop.NoTunnellingOverManyNoisyHops")
gtest_discover_tests(dynamics_tests DISCOVERY_TIMEOUT 60 TEST_FILTER ${q32_tests}
  PROPERTIES LABELS dynamics FIXTURES_REQUIRED q32 ENVIRONMENT HOPNAV_TEST_Q32_FIELD=${q32_field})
gtest_discover_tests(dynamics_tests DISCOVERY_TIMEOUT 60 TEST_FILTER -Fixture.*:${q32_tests} PROPERTIES LABELS dynamics)
# The portable and AVX2 kernels too (the widest the CPU has runs by default).
add_test(NAME dynamics_scalar_kernel
  COMMAND dynamics_tests --gtest_filter=PolyhedralGravity.*:Propagate.ErosOracleWithinOneMetreAndJacobiConserved)
set_tests_properties(dynamics_scalar_kernel PROPERTIES ENVIRONMENT HOPNAV_SCALAR_KERNEL=1 LABELS dynamics)
add_test(NAME dynamics_avx2_kernel
  COMMAND dynamics_tests --gtest_filter=PolyhedralGravity.*:Propagate.ErosOracleWithinOneMetreAndJacobiConserved)
set_tests_properties(dynamics_avx2_kernel PROPERTIES ENVIRONMENT HOPNAV_KERNEL=avx2 LABELS dynamics)
# The contact guarantee over 10^5 hops (34,000 on each of Itokawa 49k, Eros and Kleopatra, with the
# debug hook that samples every accepted arc): not in the default run, scripts/physics_check.sh.
add_test(NAME dynamics_contact_guarantee_1e5 COMMAND dynamics_tests --gtest_filter=ContactGuarantee.*)
set_tests_properties(dynamics_contact_guarantee_1e5 PROPERTIES LABELS physics_check ENVIRONMENT HOPNAV_CONTACT_HOPS=34000 TIMEOUT 5400)

hopnav_add_module(rl
  SOURCES
    src/calibration.cpp
    src/risk.cpp
    src/time_correction.cpp
    src/episode.cpp
    src/evaluate.cpp
    src/figures.cpp
    src/fqi.cpp
    src/kernel_averager.cpp
    src/hop_dataset.cpp
    src/localization.cpp
    src/onboard_table.cpp
    src/open_policy.cpp
    src/policy.cpp
    src/policy_file.cpp
    src/reachability.cpp
    src/scenario.cpp
    src/site_rules.cpp
    src/train.cpp
    src/transitions.cpp
    src/value_maps.cpp
  PUBLIC hopnav::surface_features hopnav::dynamics hopnav::viz hopnav::raycast hopnav::mesh
  PRIVATE TBB::tbb tomlplusplus::tomlplusplus fmt::fmt)

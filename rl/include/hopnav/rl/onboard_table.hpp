#pragma once
/// The policy a rover carries: per facet of the body mesh, the best grid action, looked up by the
/// nearest facet centroid to the rover's position estimate. Written as CSV, HDF5 and a C header.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>

#include "hopnav/mesh/tri_mesh.hpp"
#include "hopnav/rl/policy_file.hpp"

namespace hopnav::rl {

struct OnboardTable {
  std::string scenario;
  Points3 centroid_m;  ///< facet centroids [m, body frame]
  Eigen::VectorXi action;     ///< best grid action per facet
  Eigen::VectorXd value;      ///< its value max(0, max_a Q)
  ActionGrid grid;
  double t_max_s = 0.0;
};

/// The policy file's facet table with the centroids of `mesh` (the body it was trained on).
/// Throws InputError when the table and mesh sizes differ.
OnboardTable onboard_table(const PolicyFile& policy, const mesh::TriMesh& mesh);

/// CSV, one row per facet: facet,cx_m,cy_m,cz_m,action,psi_deg,speed_m_s,value. Atomic.
void write_onboard_csv(const OnboardTable& table, const std::filesystem::path& path);
/// HDF5: /centroid_m (F×3 float64), /action (uint8), /value (float64), /grid/psi_deg and
/// /grid/speed_m_s, attributes scenario and t_max_s. Atomic.
void write_onboard_hdf5(const OnboardTable& table, const std::filesystem::path& path);

/// What a C header version costs on board.
struct HeaderSize {
  std::size_t table_bytes = 0;      ///< int16 centroids, uint8 actions and the double constants
  double quantization_m = 0.0;      ///< largest centroid rounding error [m]
};
/// A self-contained C99 header: centroids quantized to int16 over the bounding box (scale and
/// offset per axis), uint8 actions, the grid's headings [deg] and speeds [m/s], and
/// `hopnav_lookup(x, y, z)`, the nearest-centroid action (linear scan, no allocation). The
/// identifiers are prefixed `prefix` (a C identifier). Atomic.
HeaderSize write_onboard_header(const OnboardTable& table, const std::filesystem::path& path, const std::string& prefix = "hopnav");

}  // namespace hopnav::rl

#include "hopnav/rl/onboard_table.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"

namespace hopnav::rl {

OnboardTable onboard_table(const PolicyFile& policy, const mesh::TriMesh& mesh) {
  if (policy.table.best_action.size() != mesh.num_faces()) {
    throw InputError("policy", "its facet table has " + std::to_string(policy.table.best_action.size()) + " facets, the body " +
                                   std::to_string(mesh.num_faces()));
  }
  if (policy.grid.size() > 256) throw InputError("policy", "more than 256 actions do not fit the onboard table's uint8");
  OnboardTable t;
  t.scenario = policy.scenario;
  t.centroid_m.resize(mesh.num_faces(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    t.centroid_m.row(f) = mesh::face_centroid(mesh, f).transpose();
  }
  t.action = policy.table.best_action;
  t.value = policy.table.value;
  t.grid = policy.grid;
  t.t_max_s = policy.t_max_s;
  return t;
}

void write_onboard_csv(const OnboardTable& t, const std::filesystem::path& path) {
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "facet,cx_m,cy_m,cz_m,action,psi_deg,speed_m_s,value\n");
  for (Eigen::Index f = 0; f < t.centroid_m.rows(); ++f) {
    const int a = t.action(f);
    fmt::format_to(std::back_inserter(out), "{},{:.9g},{:.9g},{:.9g},{},{:.9g},{:.9g},{:.9g}\n", f, t.centroid_m(f, 0), t.centroid_m(f, 1),
                   t.centroid_m(f, 2), a, t.grid.psi_deg(a), t.grid.speed_m_s(a), t.value(f));
  }
  core::write_file_atomically(path, std::string_view(out.data(), out.size()));
}

void write_onboard_hdf5(const OnboardTable& t, const std::filesystem::path& path) {
  core::AtomicFile file(path);
  {
    core::H5File f(file.temp_path(), core::H5File::Mode::create);
    const auto n = static_cast<std::uint64_t>(t.centroid_m.rows());
    f.write("/centroid_m", t.centroid_m.data(), {n, 3});
    std::vector<std::uint8_t> action(n);
    for (std::uint64_t i = 0; i < n; ++i) action[i] = static_cast<std::uint8_t>(t.action(static_cast<Eigen::Index>(i)));
    f.write("/action", action.data(), {n});
    f.write("/value", t.value.data(), {n});
    std::vector<double> psi, speed;
    for (int h = 0; h < t.grid.headings; ++h) psi.push_back(t.grid.psi_deg(h));
    for (int s = 0; s < t.grid.speeds; ++s) speed.push_back(t.grid.speed_m_s(s * t.grid.headings));
    f.write("/grid/psi_deg", psi.data(), {psi.size()});
    f.write("/grid/speed_m_s", speed.data(), {speed.size()});
    core::stamp_format(f, core::FileFormat{"hopnav-onboard-table", 1, "onboard table", ""});
    f.set_attribute("/", "scenario", t.scenario);
    f.set_attribute("/", "t_max_s", t.t_max_s);
    f.set_attribute("/", "action_index", std::string("heading + headings * speed (row-major: psi fastest)"));
  }
  file.commit();
}

HeaderSize write_onboard_header(const OnboardTable& t, const std::filesystem::path& path, const std::string& prefix) {
  const bool identifier = !prefix.empty() && !std::isdigit(static_cast<unsigned char>(prefix[0])) &&
                          std::all_of(prefix.begin(), prefix.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
  if (!identifier) throw InputError("--prefix", "'" + prefix + "' is not a C identifier");
  const Eigen::Index n = t.centroid_m.rows();
  if (n == 0) throw InputError("policy", "the facet table is empty");
  const Eigen::Vector3d lo = t.centroid_m.colwise().minCoeff(), hi = t.centroid_m.colwise().maxCoeff();
  // int16 codes −32767..32767 span [lo, hi] per axis: x = offset + scale·code.
  const Eigen::Vector3d offset = 0.5 * (lo + hi);
  Eigen::Vector3d scale = (hi - lo) / 65534.0;
  double rounding2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    rounding2 += 0.25 * scale(k) * scale(k);
    scale(k) = scale(k) > 0.0 ? scale(k) : 1.0;  // a flat axis: every code 0, no rounding
  }
  HeaderSize size;
  // The per-facet arrays plus the double constants (offset, scale, headings, speeds).
  size.table_bytes = static_cast<std::size_t>(n) * (3 * sizeof(std::int16_t) + 1) +
                     sizeof(double) * static_cast<std::size_t>(6 + t.grid.headings + t.grid.speeds);
  size.quantization_m = std::sqrt(rounding2);
  std::string scenario = t.scenario;  // in a C comment: no "*/"
  for (std::size_t p = scenario.find("*/"); p != std::string::npos; p = scenario.find("*/")) scenario.replace(p, 2, "* /");
  const std::string P = [&] {
    std::string s = prefix;
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    return s;
  }();
  fmt::memory_buffer o;
  auto out = std::back_inserter(o);
  fmt::format_to(out,
                 "/* Onboard hop policy written by hopnav export: scenario '{}'.\n"
                 " * Per facet of the body mesh: its centroid (int16 codes, x = offset + scale * code,\n"
                 " * body frame, metres; rounding error below {:.3g} m) and the best action (uint8).\n"
                 " * Action a: heading {}_PSI_DEG[a % {}_HEADINGS] [deg, launch frame], speed\n"
                 " * {}_SPEED_M_S[a / {}_HEADINGS] [m/s]. Tables: {} bytes. */\n",
                 scenario, size.quantization_m, P, P, P, P, size.table_bytes);
  fmt::format_to(out, "#ifndef {0}_POLICY_TABLE_H\n#define {0}_POLICY_TABLE_H\n#include <stdint.h>\n\n", P);
  fmt::format_to(out, "#define {}_FACETS {}\n#define {}_HEADINGS {}\n#define {}_SPEEDS {}\n", P, n, P, t.grid.headings, P, t.grid.speeds);
  fmt::format_to(out, "static const double {}_OFFSET_M[3] = {{{:.17g}, {:.17g}, {:.17g}}};\n", P, offset(0), offset(1), offset(2));
  fmt::format_to(out, "static const double {}_SCALE_M[3] = {{{:.17g}, {:.17g}, {:.17g}}};\n", P, scale(0), scale(1), scale(2));
  fmt::format_to(out, "static const double {}_PSI_DEG[{}] = {{", P, t.grid.headings);
  for (int h = 0; h < t.grid.headings; ++h) fmt::format_to(out, "{}{:.17g}", h ? ", " : "", t.grid.psi_deg(h));
  fmt::format_to(out, "}};\nstatic const double {}_SPEED_M_S[{}] = {{", P, t.grid.speeds);
  for (int s = 0; s < t.grid.speeds; ++s) fmt::format_to(out, "{}{:.17g}", s ? ", " : "", t.grid.speed_m_s(s * t.grid.headings));
  fmt::format_to(out, "}};\nstatic const int16_t {}_CENTROID[{}][3] = {{\n", P, n);
  for (Eigen::Index f = 0; f < n; ++f) {
    int code[3];
    for (int k = 0; k < 3; ++k) code[k] = static_cast<int>(std::lround((t.centroid_m(f, k) - offset(k)) / scale(k)));
    fmt::format_to(out, "{{{},{},{}}},{}", code[0], code[1], code[2], f % 6 == 5 ? "\n" : "");
  }
  fmt::format_to(out, "}};\nstatic const uint8_t {}_ACTION[{}] = {{\n", P, n);
  for (Eigen::Index f = 0; f < n; ++f) fmt::format_to(out, "{},{}", t.action(f), f % 24 == 23 ? "\n" : "");
  fmt::format_to(out,
                 "}};\n\n/* The best action at the facet whose centroid is nearest (x, y, z) [m, body frame]. */\n"
                 "static inline int {0}_lookup(double x, double y, double z) {{\n"
                 "  long best = 0;\n  double best_d2 = -1.0;\n"
                 "  for (long f = 0; f < {1}_FACETS; ++f) {{\n"
                 "    const double dx = {1}_OFFSET_M[0] + {1}_SCALE_M[0] * {1}_CENTROID[f][0] - x;\n"
                 "    const double dy = {1}_OFFSET_M[1] + {1}_SCALE_M[1] * {1}_CENTROID[f][1] - y;\n"
                 "    const double dz = {1}_OFFSET_M[2] + {1}_SCALE_M[2] * {1}_CENTROID[f][2] - z;\n"
                 "    const double d2 = dx * dx + dy * dy + dz * dz;\n"
                 "    if (best_d2 < 0.0 || d2 < best_d2) {{ best_d2 = d2; best = f; }}\n"
                 "  }}\n  return {1}_ACTION[best];\n}}\n\n#endif\n",
                 prefix, P);
  core::write_file_atomically(path, std::string_view(o.data(), o.size()));
  return size;
}

}  // namespace hopnav::rl

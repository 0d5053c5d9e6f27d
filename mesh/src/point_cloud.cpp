// The only file that includes PCL.
#include "hopnav/mesh/point_cloud.hpp"

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>
#include <pcl/surface/poisson.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <fstream>
#include <sstream>
#include <thread>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/limits.hpp"
#include "hopnav/mesh/repair.hpp"
#include "hopnav/mesh/validate.hpp"
#include "isolated.hpp"
#include "ply_format.hpp"
#include "text_lines.hpp"
#include "point_orientation.hpp"

namespace hopnav::mesh {

namespace {

void quiet_pcl() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

/// PCL 1.13's PCD reader crashes on some malformed headers and bodies, so the header is checked
/// here first, strictly: each key once, every value of the kind PCL assumes, sizes that add up,
/// and a body that holds the points declared (binary: bytes; compressed: its size words; ASCII:
/// one line per point with one number per field). Throws InputError naming the file.
void check_pcd_header(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string text = core::read_file(path);
  auto fail = [&](const std::string& what) { throw InputError(name, what); };
  auto integer = [&](std::string_view t, std::int64_t lo, std::int64_t hi, const char* what) {
    std::int64_t v = 0;
    if (!detail::parse_integer(t, v) || v < lo || v > hi) fail(std::string("PCD header: bad ") + what + " '" + detail::printable(t) + "'");
    return v;
  };
  std::map<std::string, std::vector<std::string_view>> keys;
  detail::Lines lines(text);
  std::string_view line;
  std::vector<std::string_view> words;
  std::size_t body_start = text.size();
  while (lines.next(line)) {
    // PCL splits header lines at every blank: one that starts with one, or holds nothing else,
    // reads as a key of its own there.
    if (line.empty() || line.front() == ' ' || line.front() == '\t') fail("PCD header: line " + std::to_string(lines.number()) + " is blank or indented");
    if (detail::find_control_character(line) != std::string_view::npos ||
        std::any_of(line.begin(), line.end(), [](char c) { return static_cast<unsigned char>(c) > 126; })) {
      fail("PCD header: a byte that is not printable ASCII in line " + std::to_string(lines.number()));
    }
    detail::split_words(line, words);
    if (words.empty() || words[0][0] == '#') continue;
    const std::string key(words[0]);
    static const char* known[] = {"VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
    if (std::none_of(std::begin(known), std::end(known), [&](const char* k) { return key == k; })) {
      fail("not a PCD file (unexpected header line '" + detail::printable(line, 40) + "')");
    }
    if (keys.count(key)) fail("PCD header: " + key + " given twice");
    keys[key].assign(words.begin() + 1, words.end());
    if (key == "DATA") {
      body_start = lines.position();
      break;
    }
  }
  for (const char* k : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS", "DATA"}) {
    if (!keys.count(k)) fail(std::string("not a PCD file (no ") + k + " line)");
  }
  const auto& fields = keys["FIELDS"];
  const auto& sizes = keys["SIZE"];
  const auto& types = keys["TYPE"];
  std::vector<std::string_view> counts = keys.count("COUNT") ? keys["COUNT"] : std::vector<std::string_view>(fields.size(), "1");
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size()) {
    fail("PCD header: FIELDS, SIZE, TYPE and COUNT disagree in length");
  }
  std::uint64_t row_bytes = 0, values_per_point = 0;
  int xyz = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::int64_t size = integer(sizes[i], 1, 8, "SIZE");
    if (size != 1 && size != 2 && size != 4 && size != 8) fail("PCD header: bad SIZE '" + detail::printable(sizes[i]) + "'");
    if (types[i] != "F" && types[i] != "I" && types[i] != "U") fail("PCD header: bad TYPE '" + detail::printable(types[i]) + "'");
    if (types[i] == "F" && size != 4 && size != 8) fail("PCD header: a float field of " + std::to_string(size) + " bytes");
    const std::int64_t count = integer(counts[i], 1, 1 << 20, "COUNT");
    row_bytes += static_cast<std::uint64_t>(size * count);
    values_per_point += static_cast<std::uint64_t>(count);
    if (fields[i] == "x" || fields[i] == "y" || fields[i] == "z") ++xyz;
  }
  if (xyz != 3) fail("PCD header has no x, y, z FIELDS");
  if (keys["WIDTH"].size() != 1 || keys["HEIGHT"].size() != 1 || keys["POINTS"].size() != 1 || keys["DATA"].size() != 1) {
    fail("PCD header: WIDTH, HEIGHT, POINTS and DATA take one value each");
  }
  const std::int64_t width = integer(keys["WIDTH"][0], 0, std::int64_t{1} << 40, "WIDTH");
  const std::int64_t height = integer(keys["HEIGHT"][0], 1, std::int64_t{1} << 40, "HEIGHT");
  const std::int64_t points = integer(keys["POINTS"][0], 0, std::int64_t{1} << 40, "POINTS");
  if (core::saturating_mul(static_cast<std::uint64_t>(width), static_cast<std::uint64_t>(height)) != static_cast<std::uint64_t>(points)) {
    fail("PCD header: WIDTH x HEIGHT does not equal POINTS");
  }
  const std::string_view data = keys["DATA"][0];
  const std::string_view body = std::string_view(text).substr(body_start);
  const std::uint64_t bytes = core::saturating_mul(static_cast<std::uint64_t>(points), row_bytes);
  if (data == "binary") {
    if (bytes > body.size()) fail("truncated: PCD header declares " + std::to_string(points) + " points");
  } else if (data == "binary_compressed") {
    if (body.size() < 8) fail("truncated: a compressed PCD body without its sizes");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, body.data(), 4);
    std::memcpy(&uncompressed, body.data() + 4, 4);
    if (uncompressed != bytes || 8 + std::uint64_t{compressed} > body.size()) {
      fail("truncated or corrupt compressed PCD body (" + std::to_string(compressed) + " bytes for " + std::to_string(uncompressed) + ")");
    }
  } else if (data == "ascii") {
    detail::Lines rows(body);
    std::int64_t seen = 0;
    double x = 0.0;
    while (seen < points && rows.next(line)) {
      detail::split_words(line, words);
      if (words.empty()) continue;
      if (words.size() != values_per_point) fail("PCD point " + std::to_string(seen) + ": expected " + std::to_string(values_per_point) + " values");
      for (const std::string_view w : words) {
        if (!detail::parse_number(w, x)) fail("PCD point " + std::to_string(seen) + ": not a number: '" + detail::printable(w) + "'");
      }
      ++seen;
    }
    if (seen < points) fail("truncated: PCD header declares " + std::to_string(points) + " points, the file holds " + std::to_string(seen));
  } else {
    fail("PCD header: unknown DATA kind '" + detail::printable(data) + "'");
  }
  // PCL sizes its buffers by the header (a compressed body can claim anything).
  core::check_input_allocation(name, core::saturating_mul(bytes, 4), "reading the PCD's " + std::to_string(points) + " points");
}

/// x, y, z of every point of a cloud PCL has read, each field's offset, type and extent checked
/// against the point layout first (pcl::fromPCLPointCloud2 trusts them and overruns its buffer
/// when they disagree).
TriMesh points_of(const pcl::PCLPointCloud2& blob, const std::string& name) {
  const std::uint64_t n = std::uint64_t{blob.width} * blob.height;
  if (blob.point_step == 0 || blob.data.size() / blob.point_step < n) throw InputError(name, "the point cloud's data is shorter than its points");
  const pcl::PCLPointField* axis[3] = {nullptr, nullptr, nullptr};
  for (const auto& f : blob.fields) {
    if (f.name.size() == 1 && f.name[0] >= 'x' && f.name[0] <= 'z') axis[f.name[0] - 'x'] = &f;
  }
  for (const auto* f : axis) {
    if (!f) throw InputError(name, "the point cloud has no x, y, z fields");
    const int size = pcl::getFieldSize(f->datatype);
    if (size == 0 || std::uint64_t{f->offset} + static_cast<std::uint64_t>(size) > blob.point_step) {
      throw InputError(name, "the point cloud's field " + f->name + " lies outside its points");
    }
  }
  TriMesh points;
  points.vertices.resize(static_cast<Eigen::Index>(n), 3);
  for (std::uint64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const std::uint8_t* p = blob.data.data() + i * blob.point_step + axis[a]->offset;
      double v = 0.0;
      auto get = [&]<typename T>(T) {
        T t;
        std::memcpy(&t, p, sizeof t);
        v = static_cast<double>(t);
      };
      switch (axis[a]->datatype) {
        case pcl::PCLPointField::INT8: get(std::int8_t{}); break;
        case pcl::PCLPointField::UINT8: get(std::uint8_t{}); break;
        case pcl::PCLPointField::INT16: get(std::int16_t{}); break;
        case pcl::PCLPointField::UINT16: get(std::uint16_t{}); break;
        case pcl::PCLPointField::INT32: get(std::int32_t{}); break;
        case pcl::PCLPointField::UINT32: get(std::uint32_t{}); break;
        case pcl::PCLPointField::FLOAT32: get(float{}); break;
        case pcl::PCLPointField::FLOAT64: get(double{}); break;
        default: throw InputError(name, "the point cloud's field " + axis[a]->name + " has an unknown type");
      }
      points.vertices(static_cast<Eigen::Index>(i), a) = v;
    }
  }
  return points;
}

/// A point-only PLY's body checked against its header before PCL reads it (ply_format.hpp).
void check_ply_points(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string bytes = core::read_file(path);
  const detail::PlyHeader header = detail::parse_ply_header(bytes, name);
  const int v = header.find("vertex");
  if (v < 0) throw InputError(name, "the PLY has no vertex element");
  const detail::PlyElement& vertex = header.elements[static_cast<std::size_t>(v)];
  for (const char* axis : {"x", "y", "z"}) {
    const int p = vertex.find(axis);
    if (p < 0 || vertex.properties[static_cast<std::size_t>(p)].list) throw InputError(name, std::string("the PLY's vertices have no scalar ") + axis);
  }
  if (vertex.count == 0) throw InputError(name, "the point cloud holds no points");
  // PCL's PLY reader asserts on list properties of vertices and on elements it does not know.
  for (const detail::PlyProperty& p : vertex.properties) {
    if (p.list) throw InputError(name, "the PLY's vertices have a list property (" + p.name + ")");
  }
  for (const detail::PlyElement& e : header.elements) {
    if (&e != &vertex && e.count > 0) throw InputError(name, "a point cloud PLY holds only vertices, not " + e.name + " rows");
  }
  detail::walk_ply_body(bytes, header, name, [](const detail::PlyValue&) {});
  core::check_input_allocation(name, core::saturating_mul(header.elements[static_cast<std::size_t>(v)].count, 256), "reading the PLY's points");
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

bool is_point_cloud_file(const std::filesystem::path& path) {
  const std::string ext = core::lower_extension(path);
  if (ext == "pcd") return true;
  if (ext != "ply") return false;
  std::ifstream in(path, std::ios::binary);
  std::string head(1u << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  try {
    return detail::ply_is_point_cloud(detail::parse_ply_header(head, path.string()));
  } catch (const InputError&) {
    return false;
  }
}

LoadedPointCloud load_point_cloud(const std::filesystem::path& path, const LoadOptions& options) {
  quiet_pcl();
  const std::string name = path.string();
  core::require_regular_file(path);
  const std::string ext = core::lower_extension(path);
  if (ext == "pcd") {
    check_pcd_header(path);
  } else if (ext == "ply") {
    check_ply_points(path);
  } else {
    throw InputError(name, "not a point-cloud format (use .pcd or a point-only .ply)");
  }
  std::error_code ec;
  const auto bytes = static_cast<std::uint64_t>(std::filesystem::file_size(path, ec));
  // PCL's readers crash on some malformed files that pass the checks above (PCL 1.13): they run
  // in a child process (isolated.hpp).
  const std::string reply = detail::run_isolated(name, bytes, "PCL's " + upper(ext) + " reader", [&] {
    pcl::PCLPointCloud2 blob;
    int status = -1;
    try {
      if (ext == "pcd") {
        pcl::PCDReader reader;
        status = reader.read(name, blob);
      } else {
        pcl::PLYReader reader;
        status = reader.read(name, blob);
      }
    } catch (const std::bad_alloc&) {
      throw;  // reported as the memory limit by run_isolated
    } catch (const std::exception& e) {
      throw InputError(name, std::string("cannot read point cloud: ") + e.what());
    }
    if (status < 0) throw InputError(name, "cannot read point cloud (malformed " + ext + " file)");
    return detail::pack_mesh(points_of(blob, name), {}, false);
  });
  std::vector<std::string> unused_notes;
  bool unused = false;
  LoadedPointCloud out;
  out.points = detail::unpack_mesh(reply, unused_notes, unused).vertices;
  if (out.points.rows() == 0) throw InputError(name, "the point cloud holds no points");
  out.format = ext + " (pcl)";
  for (Eigen::Index i = 0; i < out.points.rows(); ++i) {
    if (!out.points.row(i).allFinite()) throw InputError(name, "point " + std::to_string(i) + " has a non-finite coordinate");
  }
  const Eigen::RowVector3d extent = out.points.colwise().maxCoeff() - out.points.colwise().minCoeff();
  out.units = choose_units(extent.maxCoeff(), options);
  out.points *= out.units.to_metres();
  return out;
}

std::optional<TriMesh> read_ply_with_pcl(const std::filesystem::path& path) {
  quiet_pcl();
  pcl::PolygonMesh polygons;
  try {
    pcl::PLYReader reader;
    if (reader.read(path.string(), polygons) < 0) return std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;
  }
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2(polygons.cloud, vertices);
  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    mesh.vertices.row(static_cast<Eigen::Index>(i)) << vertices[i].x, vertices[i].y, vertices[i].z;
  }
  std::vector<std::array<std::int32_t, 3>> tris;
  for (const auto& poly : polygons.polygons) {
    for (std::size_t k = 2; k < poly.vertices.size(); ++k) {
      const std::uint32_t a = poly.vertices[0], b = poly.vertices[k - 1], c = poly.vertices[k];
      if (a >= vertices.size() || b >= vertices.size() || c >= vertices.size()) return std::nullopt;
      tris.push_back({static_cast<std::int32_t>(a), static_cast<std::int32_t>(b), static_cast<std::int32_t>(c)});
    }
  }
  mesh.faces.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t f = 0; f < tris.size(); ++f) mesh.faces.row(static_cast<Eigen::Index>(f)) << tris[f][0], tris[f][1], tris[f][2];
  return mesh;
}

ReconstructionResult reconstruct_surface(const Points3& points, const ReconstructionOptions& options) {
  quiet_pcl();
  ReconstructionResult result;
  result.input_points = points.rows();
  if (points.rows() < 100) throw InputError("", "too few points to reconstruct a surface (" + std::to_string(points.rows()) + ")");
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(static_cast<std::size_t>(points.rows()));
  // PCL is single precision: work relative to the centroid to keep sub-millimetre resolution.
  const Eigen::RowVector3d centre = points.colwise().mean();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::RowVector3d p = points.row(i) - centre;
    (*cloud)[static_cast<std::size_t>(i)] = pcl::PointXYZ(static_cast<float>(p(0)), static_cast<float>(p(1)), static_cast<float>(p(2)));
  }

  pcl::PointCloud<pcl::PointXYZ>::Ptr filtered(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(cloud);
  sor.setMeanK(options.outlier_neighbours);
  sor.setStddevMulThresh(options.outlier_stddev);
  sor.filter(*filtered);
  result.outliers_removed = static_cast<std::int64_t>(cloud->size() - filtered->size());
  if (filtered->size() < 100) throw InputError("", "too few points left after outlier removal");

  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimator(static_cast<unsigned>(threads));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  estimator.setInputCloud(filtered);
  estimator.setSearchMethod(tree);
  estimator.setKSearch(options.normal_neighbours);
  pcl::PointCloud<pcl::Normal> normals;
  estimator.compute(normals);

  Points3 kept(static_cast<Eigen::Index>(filtered->size()), 3);
  Eigen::MatrixX3d n(static_cast<Eigen::Index>(filtered->size()), 3);
  for (std::size_t i = 0; i < filtered->size(); ++i) {
    const auto& p = (*filtered)[i];
    kept.row(static_cast<Eigen::Index>(i)) << p.x, p.y, p.z;
    const auto& q = normals[i];
    n.row(static_cast<Eigen::Index>(i)) << q.normal_x, q.normal_y, q.normal_z;
    if (!n.row(static_cast<Eigen::Index>(i)).allFinite()) n.row(static_cast<Eigen::Index>(i)) << 0.0, 0.0, 0.0;
  }
  detail::orient_normals_outward(kept, n, options.normal_neighbours);

  pcl::PointCloud<pcl::PointNormal>::Ptr oriented(new pcl::PointCloud<pcl::PointNormal>);
  oriented->reserve(filtered->size());
  for (Eigen::Index i = 0; i < kept.rows(); ++i) {
    if (n.row(i).squaredNorm() == 0.0) continue;
    pcl::PointNormal pn;
    pn.x = static_cast<float>(kept(i, 0));
    pn.y = static_cast<float>(kept(i, 1));
    pn.z = static_cast<float>(kept(i, 2));
    pn.normal_x = static_cast<float>(n(i, 0));
    pn.normal_y = static_cast<float>(n(i, 1));
    pn.normal_z = static_cast<float>(n(i, 2));
    oriented->push_back(pn);
  }

  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(options.poisson_depth);
  poisson.setSamplesPerNode(static_cast<float>(options.poisson_samples_per_node));
  poisson.setThreads(threads);
  poisson.setInputCloud(oriented);
  pcl::PolygonMesh polygons;
  poisson.reconstruct(polygons);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2(polygons.cloud, vertices);

  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    mesh.vertices.row(static_cast<Eigen::Index>(i)) =
        Eigen::RowVector3d(vertices[i].x, vertices[i].y, vertices[i].z) + centre;
  }
  std::vector<std::array<std::int32_t, 3>> tris;
  for (const auto& poly : polygons.polygons) {
    // Poisson gives triangles; split any larger polygon as a fan.
    for (std::size_t k = 2; k < poly.vertices.size(); ++k) {
      tris.push_back({static_cast<std::int32_t>(poly.vertices[0]), static_cast<std::int32_t>(poly.vertices[k - 1]),
                      static_cast<std::int32_t>(poly.vertices[k])});
    }
  }
  if (tris.empty()) throw InputError("", "Poisson reconstruction produced no surface");
  mesh.faces.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t f = 0; f < tris.size(); ++f) {
    mesh.faces.row(static_cast<Eigen::Index>(f)) << tris[f][0], tris[f][1], tris[f][2];
  }
  // PCL's Poisson mesher occasionally leaves a few marching-cubes cracks ("vertex pair not in
  // list"); they are small holes that repair fills.
  RepairOptions repair;
  repair.max_hole_edges = 200;
  RepairResult repaired = repair_mesh(mesh, repair);
  result.notes = repaired.changes;
  ValidationOptions check;
  check.check_self_intersections = false;
  const MeshReport report = validate_mesh(repaired.mesh, check);
  if (!report.closed() || !report.manifold()) {
    throw InputError("", "the reconstructed surface is not closed (" + std::to_string(report.boundary_edges) +
                             " boundary edges); try a larger --poisson-depth or denser points");
  }
  result.mesh = std::move(repaired.mesh);
  return result;
}

}  // namespace hopnav::mesh

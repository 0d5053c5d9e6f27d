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
#include <fstream>
#include <sstream>
#include <thread>

#include "hopnav/mesh/error.hpp"
#include "hopnav/mesh/file_io.hpp"
#include "hopnav/mesh/limits.hpp"
#include "hopnav/mesh/repair.hpp"
#include "hopnav/mesh/validate.hpp"
#include "isolated.hpp"
#include "ply_format.hpp"
#include "point_orientation.hpp"

namespace hopnav::mesh {

namespace {

void quiet_pcl() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

/// PCL 1.13's PCD reader crashes on some malformed headers, so the header is checked here first:
/// the fields PCL relies on must be present and consistent, and the declared points must fit in
/// the file. Throws InputError naming the file.
void check_pcd_header(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string text = read_file(path);
  std::istringstream in(text);
  std::string line;
  std::size_t fields = 0, sizes = 0, types = 0, counts = 0;
  long long width = -1, height = -1, points = -1;
  std::string data;
  std::size_t row_bytes = 0;
  bool has_x = false;
  while (data.empty() && std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    std::vector<std::string> values;
    for (std::string v; words >> v;) values.push_back(v);
    if (key == "FIELDS") {
      fields = values.size();
      for (const auto& v : values) has_x |= v == "x";
    } else if (key == "SIZE") {
      sizes = values.size();
      for (const auto& v : values) row_bytes += static_cast<std::size_t>(std::max(0, std::atoi(v.c_str())));
    } else if (key == "TYPE") {
      types = values.size();
    } else if (key == "COUNT") {
      counts = values.size();
    } else if (key == "WIDTH" && values.size() == 1) {
      width = std::atoll(values[0].c_str());
    } else if (key == "HEIGHT" && values.size() == 1) {
      height = std::atoll(values[0].c_str());
    } else if (key == "POINTS" && values.size() == 1) {
      points = std::atoll(values[0].c_str());
    } else if (key == "DATA" && values.size() == 1) {
      data = values[0];
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      throw InputError(name, "not a PCD file (unexpected header line '" + line.substr(0, 40) + "')");
    }
  }
  if (data.empty()) throw InputError(name, "not a PCD file (no DATA line)");
  if (fields == 0 || !has_x) throw InputError(name, "PCD header has no x, y, z FIELDS");
  if (sizes != fields || types != fields || (counts != 0 && counts != fields)) {
    throw InputError(name, "PCD header: FIELDS, SIZE, TYPE and COUNT disagree in length");
  }
  if (width < 0 || height < 1 || points < 0 || width * height != points) {
    throw InputError(name, "PCD header: WIDTH x HEIGHT does not equal POINTS");
  }
  const auto body = static_cast<std::size_t>(text.size() - std::min<std::size_t>(text.size(), static_cast<std::size_t>(in.tellg())));
  if (data == "binary" && static_cast<std::size_t>(points) * row_bytes > body) {
    throw InputError(name, "truncated: PCD header declares " + std::to_string(points) + " points");
  }
  if (data != "ascii" && data != "binary" && data != "binary_compressed") {
    throw InputError(name, "PCD header: unknown DATA kind '" + data + "'");
  }
  // PCL sizes its buffers by the header (a compressed body can claim anything).
  check_input_allocation(name, saturating_mul(saturating_mul(static_cast<std::uint64_t>(points), std::max<std::size_t>(row_bytes, 1)), 4),
                         "reading the PCD's " + std::to_string(points) + " points");
}

/// A point-only PLY's body checked against its header before PCL reads it (ply_format.hpp).
void check_ply_points(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string bytes = read_file(path);
  const detail::PlyHeader header = detail::parse_ply_header(bytes, name);
  const int v = header.find("vertex");
  if (v < 0 || header.elements[static_cast<std::size_t>(v)].find("x") < 0) throw InputError(name, "the PLY has no vertex element with x, y, z");
  detail::walk_ply_body(bytes, header, name, [](const detail::PlyValue&) {});
  check_input_allocation(name, saturating_mul(header.elements[static_cast<std::size_t>(v)].count, 256), "reading the PLY's points");
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

bool is_point_cloud_file(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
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
  require_regular_file(path);
  const std::string ext = lower_extension(path);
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
    } catch (const std::exception& e) {
      throw InputError(name, std::string("cannot read point cloud: ") + e.what());
    }
    if (status < 0) throw InputError(name, "cannot read point cloud (malformed " + ext + " file)");
    bool has_xyz = false;
    for (const auto& field : blob.fields) has_xyz |= field.name == "x";
    if (!has_xyz) throw InputError(name, "the point cloud has no x, y, z fields");
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl::fromPCLPointCloud2(blob, cloud);
    TriMesh points;
    points.vertices.resize(static_cast<Eigen::Index>(cloud.size()), 3);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      points.vertices.row(static_cast<Eigen::Index>(i)) << cloud[i].x, cloud[i].y, cloud[i].z;
    }
    return detail::pack_mesh(points, {}, false);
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

ReconstructionResult reconstruct_surface(const Points& points, const ReconstructionOptions& options) {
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

  Points kept(static_cast<Eigen::Index>(filtered->size()), 3);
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

#include "hopnav/viz/web_page.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/raycast/scene.hpp"

namespace hopnav::viz {
namespace detail {
std::string three_js();  // three.min.js and OrbitControls.js (web_assets.cpp, generated at build time)
}

namespace {

/// Base64 of raw bytes (RFC 4648): the page carries its arrays as base64 typed-array buffers
/// (a third of JSON numbers' size, exact floats). None of the project's libraries offers an
/// encoder, and it is a dozen lines.
std::string base64(const void* data, std::size_t n) {
  static const char* const abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const unsigned v = static_cast<unsigned>(p[i]) << 16 | (i + 1 < n ? static_cast<unsigned>(p[i + 1]) << 8 : 0u) | (i + 2 < n ? p[i + 2] : 0u);
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += i + 1 < n ? abc[(v >> 6) & 63] : '=';
    out += i + 2 < n ? abc[v & 63] : '=';
  }
  return out;
}

template <typename T>
std::string base64_of(const std::vector<T>& v) {
  return base64(v.data(), v.size() * sizeof(T));
}

/// The fields carried onto `to` (a simplification of `from`): each vertex takes the barycentric
/// blend at the nearest point of the original surface (its nearest corner where a corner has no value).
std::vector<PageField> transfer_fields(const mesh::TriMesh& from, const mesh::TriMesh& to, const std::vector<PageField>& fields) {
  const raycast::Scene scene(from);
  Points3 point;
  Eigen::VectorXd distance;
  Eigen::VectorXi face;
  scene.closest_points(to.vertices, point, distance, face);
  std::vector<PageField> out = fields;
  for (auto& f : out) f.values.resize(to.num_vertices());
  for (Eigen::Index v = 0; v < to.num_vertices(); ++v) {
    const Eigen::Index t = face(v);
    Eigen::Vector3d bary(1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0);
    int feature = 0;
    const Eigen::Vector3d a = from.vertices.row(from.faces(t, 0)).transpose(), b = from.vertices.row(from.faces(t, 1)).transpose(),
                          c = from.vertices.row(from.faces(t, 2)).transpose();
    (void)raycast::closest_point_on_triangle(to.vertices.row(v).transpose(), a, b, c, bary, feature);
    int nearest = 0;
    bary.maxCoeff(&nearest);
    for (std::size_t k = 0; k < fields.size(); ++k) {
      double x = 0.0;
      bool finite = true;
      for (int j = 0; j < 3; ++j) {
        const double y = fields[k].values(from.faces(t, j));
        finite = finite && std::isfinite(y);
        x += bary(j) * y;
      }
      out[k].values(v) = finite ? x : fields[k].values(from.faces(t, nearest));
    }
  }
  return out;
}

const char* const kTemplate = R"hopnav_page(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>@TITLE@</title>
<style>
html,body{margin:0;height:100%;overflow:hidden;background:#181818;color:#eee;font:13px/1.4 sans-serif}
#view{position:absolute;inset:0}
.box{position:absolute;background:rgba(0,0,0,.62);padding:8px 10px;border-radius:4px}
#panel{top:8px;left:8px}#info{left:8px;bottom:8px;white-space:pre;font-family:monospace;min-width:18em}
#legend{right:10px;top:10px;width:150px}#bar{width:22px;height:260px;display:block;float:left;margin-right:8px}
#ticks{height:260px;position:relative;margin-left:32px}#ticks div{position:absolute;left:0;font-family:monospace}
#label{clear:both;padding-top:6px}select{font:inherit}
</style></head><body>
<div id="view"></div>
<div id="panel" class="box"><b>@TITLE@</b><br>field <select id="field"></select>
<label id="pathsbox"><input type="checkbox" id="paths" checked> hop paths</label><br><span id="stats"></span></div>
<div id="legend" class="box"><canvas id="bar" width="1" height="256"></canvas><div id="ticks"><div id="hi" style="top:0"></div>
<div id="mid" style="top:122px"></div><div id="lo" style="bottom:0"></div></div><div id="label"></div></div>
<div id="info" class="box">click the surface for a facet's values</div>
<pre id="selftest" style="display:none"></pre>
<script>@THREE@</script>
<script id="hopnav-data" type="application/json">@DATA@</script>
<script>
(function () {
  "use strict";
  var errors = [];
  window.addEventListener("error", function (e) { errors.push(String(e.message)); });
  var consoleError = console.error;
  console.error = function () { errors.push(Array.prototype.join.call(arguments, " ")); consoleError.apply(console, arguments); };
  function decode(s, T) {
    var bin = atob(s), u8 = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; ++i) u8[i] = bin.charCodeAt(i);
    return new T(u8.buffer);
  }
  var D = JSON.parse(document.getElementById("hopnav-data").textContent);
  var pos = decode(D.positions, Float32Array), idx = decode(D.indices, Uint32Array), lut = decode(D.colormap, Uint8Array);
  var fields = D.fields.map(function (f) { return {key: f.key, label: f.label, lo: f.lo, hi: f.hi, decimals: f.decimals, values: decode(f.values, Float32Array)}; });
  var nv = pos.length / 3, nf = idx.length / 3;
  var view = document.getElementById("view");
  var renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  view.appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0x181818);
  var geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(pos, 3));
  geometry.setIndex(new THREE.BufferAttribute(idx, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  var colours = new Float32Array(3 * nv);
  geometry.setAttribute("color", new THREE.BufferAttribute(colours, 3));
  var material = new THREE.MeshLambertMaterial({vertexColors: THREE.VertexColors, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1});
  var surface = new THREE.Mesh(geometry, material);
  scene.add(surface);
  var c = geometry.boundingSphere.center, r = geometry.boundingSphere.radius;
  var camera = new THREE.PerspectiveCamera(30, window.innerWidth / window.innerHeight, r / 100, r * 100);
  camera.position.set(c.x + 2.2 * r, c.y + 2.2 * r, c.z + 1.6 * r);
  camera.up.set(0, 0, 1);
  camera.lookAt(c);
  scene.add(new THREE.AmbientLight(0xffffff, 0.35));
  var headlight = new THREE.DirectionalLight(0xffffff, 0.75);
  camera.add(headlight);
  scene.add(camera);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(c);
  controls.update();
  function lines(data) {
    var g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(decode(data, Float32Array), 3));
    return g;
  }
  D.rings.forEach(function (ring) {
    scene.add(new THREE.LineSegments(lines(ring.segments), new THREE.LineBasicMaterial({color: new THREE.Color(ring.colour[0], ring.colour[1], ring.colour[2])})));
  });
  var pathGroup = new THREE.Group();
  D.paths.forEach(function (p) { pathGroup.add(new THREE.Line(lines(p), new THREE.LineBasicMaterial({color: 0xffffff}))); });
  scene.add(pathGroup);
  document.getElementById("pathsbox").style.display = D.paths.length ? "" : "none";
  document.getElementById("paths").addEventListener("change", function (e) { pathGroup.visible = e.target.checked; draw(); });
  document.getElementById("stats").textContent = nf + " faces, " + nv + " vertices" + (D.simplified ? " (simplified from " + D.source_faces + ")" : "") +
      ", " + D.rings.length + " rings, " + D.paths.length + " paths";
  var select = document.getElementById("field");
  fields.forEach(function (f, i) { var o = document.createElement("option"); o.value = String(i); o.textContent = f.key; select.appendChild(o); });
  var current = 0;
  function fmt(x, d) { return isFinite(x) ? x.toFixed(d) : "-"; }
  function setField(i) {
    current = i;
    select.value = String(i);
    var f = fields[i], span = f.hi > f.lo ? f.hi - f.lo : 1;
    for (var v = 0; v < nv; ++v) {
      var x = f.values[v];
      if (!isFinite(x)) { colours[3 * v] = colours[3 * v + 1] = colours[3 * v + 2] = 0.45; continue; }
      var k = Math.max(0, Math.min(255, Math.round(255 * (x - f.lo) / span)));
      colours[3 * v] = lut[3 * k] / 255; colours[3 * v + 1] = lut[3 * k + 1] / 255; colours[3 * v + 2] = lut[3 * k + 2] / 255;
    }
    geometry.attributes.color.needsUpdate = true;
    var bar = document.getElementById("bar"), ctx = bar.getContext("2d"), img = ctx.createImageData(1, 256);
    for (var j = 0; j < 256; ++j) { var q = 255 - j; img.data[4 * j] = lut[3 * q]; img.data[4 * j + 1] = lut[3 * q + 1]; img.data[4 * j + 2] = lut[3 * q + 2]; img.data[4 * j + 3] = 255; }
    ctx.putImageData(img, 0, 0);
    document.getElementById("hi").textContent = fmt(f.hi, f.decimals);
    document.getElementById("mid").textContent = fmt(0.5 * (f.lo + f.hi), f.decimals);
    document.getElementById("lo").textContent = fmt(f.lo, f.decimals);
    document.getElementById("label").textContent = f.label;
    draw();
  }
  select.addEventListener("change", function () { setField(Number(select.value)); });
  var raycaster = new THREE.Raycaster(), pointer = new THREE.Vector2(), down = null;
  function pick(x, y) {
    pointer.set(2 * x / window.innerWidth - 1, -2 * y / window.innerHeight + 1);
    raycaster.setFromCamera(pointer, camera);
    var hit = raycaster.intersectObject(surface)[0];
    if (!hit) return null;
    var face = hit.faceIndex, best = -1, bestD = Infinity;
    for (var j = 0; j < 3; ++j) {
      var v = idx[3 * face + j], dx = pos[3 * v] - hit.point.x, dy = pos[3 * v + 1] - hit.point.y, dz = pos[3 * v + 2] - hit.point.z, d = dx * dx + dy * dy + dz * dz;
      if (d < bestD) { bestD = d; best = v; }
    }
    var lines = ["facet " + face + (D.simplified ? " (of the simplified surface)" : "") + ", vertex " + best,
                 "at (" + hit.point.x.toFixed(1) + ", " + hit.point.y.toFixed(1) + ", " + hit.point.z.toFixed(1) + ") m"];
    fields.forEach(function (f) { lines.push(f.label + ": " + fmt(f.values[best], f.decimals)); });
    document.getElementById("info").textContent = lines.join("\n");
    return {face: face, vertex: best, text: lines.join("\n")};
  }
  renderer.domElement.addEventListener("pointerdown", function (e) { down = [e.clientX, e.clientY]; });
  renderer.domElement.addEventListener("pointerup", function (e) {
    if (down && Math.abs(e.clientX - down[0]) + Math.abs(e.clientY - down[1]) < 5) pick(e.clientX, e.clientY);
    down = null;
  });
  function draw() { renderer.render(scene, camera); }
  controls.addEventListener("change", draw);
  window.addEventListener("resize", function () {
    camera.aspect = window.innerWidth / window.innerHeight; camera.updateProjectionMatrix(); renderer.setSize(window.innerWidth, window.innerHeight); draw();
  });
  setField(0);
  // The scripted check (tests/apps/web_page.sh): open the page with #selftest; the results land
  // in <pre id="selftest"> as JSON: what loaded, whether the WebGL canvas's own pixels vary and
  // change with the field, whether a click finds a facet, and every error logged.
  if (location.hash === "#selftest") {
    var gl = renderer.getContext();
    function pixels() {
      draw();
      var w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, px = new Uint8Array(4 * w * h);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      return px;
    }
    function distinct(px) { var s = {}; var n = 0; for (var i = 0; i < px.length; i += 4) { var k = (px[i] << 16) | (px[i + 1] << 8) | px[i + 2]; if (!s[k]) { s[k] = 1; ++n; } } return n; }
    // Every field in turn: the canvas's distinct colours, the pixels that differ from the first
    // field's, and whether the selector and the colour-bar label followed.
    var first = pixels(), seen = [], changed = [], switched = [];
    for (var k = 0; k < fields.length; ++k) {
      setField(k);
      var px = pixels(), n = 0;
      for (var i = 0; i < first.length; i += 4) if (first[i] !== px[i] || first[i + 1] !== px[i + 1] || first[i + 2] !== px[i + 2]) ++n;
      seen.push(distinct(px));
      changed.push(n);
      switched.push(select.value === String(k) && document.getElementById("label").textContent === fields[k].label);
    }
    setField(0);
    var clicked = pick(window.innerWidth / 2, window.innerHeight / 2);
    var result = {faces: nf, vertices: nv, fields: fields.map(function (f) { return f.key; }), rings: D.rings.length, paths: D.paths.length,
                  canvas: [gl.drawingBufferWidth, gl.drawingBufferHeight], distinct_colours: seen, changed_pixels: changed,
                  switched: switched, clicked_face: clicked ? clicked.face : -1, clicked_text: clicked ? clicked.text : "", errors: errors};
    document.getElementById("selftest").textContent = JSON.stringify(result);
    document.title = "selftest done";
  }
})();
</script>
</body></html>
)hopnav_page";

void replace_all(std::string& s, const std::string& what, const std::string& with) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + with.size())) s.replace(at, what.size(), with);
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    if (ch == '<') out += "&lt;";
    else if (ch == '>') out += "&gt;";
    else if (ch == '&') out += "&amp;";
    else if (ch == '"') out += "&quot;";
    else out += ch;
  }
  return out;
}

}  // namespace

Points3 sphere_cut_segments(const mesh::TriMesh& mesh, const Eigen::Vector3d& centre, double radius_m) {
  std::vector<Eigen::Vector3d> points;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d p[3];
    double d[3];
    for (int j = 0; j < 3; ++j) {
      p[j] = mesh.vertices.row(mesh.faces(f, j)).transpose();
      d[j] = (p[j] - centre).norm() - radius_m;
    }
    std::vector<Eigen::Vector3d> cut;
    for (int j = 0; j < 3; ++j) {
      const int k = (j + 1) % 3;
      if ((d[j] < 0.0) != (d[k] < 0.0)) cut.push_back(p[j] + (d[j] / (d[j] - d[k])) * (p[k] - p[j]));
    }
    if (cut.size() == 2) {
      points.push_back(cut[0]);
      points.push_back(cut[1]);
    }
  }
  Points3 out(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return out;
}

std::string value_map_page(const mesh::TriMesh& mesh, const std::vector<PageField>& fields, const std::vector<SurfaceRing>& rings,
                           const std::vector<Points3>& paths, const PageOptions& options, PageStats* stats) {
  if (mesh.num_faces() == 0) throw InputError("page", "the mesh has no faces");
  if (fields.empty()) throw InputError("page", "no field to show");
  for (const auto& f : fields) {
    if (f.values.size() != mesh.num_vertices()) throw InputError("page", "field '" + f.key + "' does not have one value per vertex");
  }
  PageStats st;
  st.source_faces = mesh.num_faces();
  mesh::TriMesh shown;
  std::vector<PageField> shown_fields;
  if (options.max_faces > 0 && mesh.num_faces() > options.max_faces) {
    shown = mesh::simplify_mesh(mesh, options.max_faces);
    shown_fields = transfer_fields(mesh, shown, fields);
    st.simplified = true;
  }
  const mesh::TriMesh& m = st.simplified ? shown : mesh;
  const std::vector<PageField>& fs = st.simplified ? shown_fields : fields;
  st.faces = m.num_faces();
  st.vertices = m.num_vertices();
  // float32 positions: 8 mm steps at 100 km from the origin, far below any facet of such a body.
  std::vector<float> positions(static_cast<std::size_t>(3 * m.num_vertices()));
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) {
    for (int j = 0; j < 3; ++j) positions[static_cast<std::size_t>(3 * v + j)] = static_cast<float>(m.vertices(v, j));
  }
  std::vector<std::uint32_t> indices(static_cast<std::size_t>(3 * m.num_faces()));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int j = 0; j < 3; ++j) indices[static_cast<std::size_t>(3 * f + j)] = static_cast<std::uint32_t>(m.faces(f, j));
  }
  std::vector<std::uint8_t> lut(256 * 3);
  for (int k = 0; k < 256; ++k) {
    const Rgb c = colour_at(options.colormap, k / 255.0);
    for (int j = 0; j < 3; ++j) lut[static_cast<std::size_t>(3 * k + j)] = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(static_cast<double>(c[j]), 0.0, 1.0)));
  }
  nlohmann::json data;
  data["positions"] = base64_of(positions);
  data["indices"] = base64_of(indices);
  data["colormap"] = base64_of(lut);
  data["simplified"] = st.simplified;
  data["source_faces"] = st.source_faces;
  data["fields"] = nlohmann::json::array();
  for (const auto& f : fs) {
    std::vector<float> values(static_cast<std::size_t>(f.values.size()));
    for (Eigen::Index v = 0; v < f.values.size(); ++v) {
      values[static_cast<std::size_t>(v)] = std::isfinite(f.values(v)) ? static_cast<float>(f.values(v)) : std::numeric_limits<float>::quiet_NaN();
    }
    data["fields"].push_back({{"key", f.key}, {"label", f.label}, {"lo", f.range.lo}, {"hi", f.range.hi}, {"decimals", f.decimals}, {"values", base64_of(values)}});
  }
  data["rings"] = nlohmann::json::array();
  for (const auto& r : rings) {
    const Points3 seg = sphere_cut_segments(m, r.centre, r.radius_m);
    std::vector<float> xyz(static_cast<std::size_t>(seg.size()));
    for (Eigen::Index i = 0; i < seg.rows(); ++i) {
      for (int j = 0; j < 3; ++j) xyz[static_cast<std::size_t>(3 * i + j)] = static_cast<float>(seg(i, j));
    }
    st.ring_segments += seg.rows() / 2;
    data["rings"].push_back({{"segments", base64_of(xyz)}, {"colour", {r.colour[0], r.colour[1], r.colour[2]}}});
  }
  data["paths"] = nlohmann::json::array();
  for (const auto& p : paths) {
    std::vector<float> xyz(static_cast<std::size_t>(p.size()));
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      for (int j = 0; j < 3; ++j) xyz[static_cast<std::size_t>(3 * i + j)] = static_cast<float>(p(i, j));
    }
    st.path_points += p.rows();
    data["paths"].push_back(base64_of(xyz));
  }
  std::string json = data.dump();
  replace_all(json, "</", "<\\/");  // never close the <script> element that holds it
  std::string page = kTemplate;
  const std::string title = html_escape(options.title);
  replace_all(page, "@TITLE@", title);
  // The large parts last (data, which follows three.js in the page, first), so that no search runs through them.
  const std::size_t at_three = page.find("@THREE@"), at_data = page.find("@DATA@");
  page.replace(at_data, 6, json);
  page.replace(at_three, 7, detail::three_js());
  st.bytes = page.size();
  if (stats) *stats = st;
  return page;
}

PageStats write_value_map_page(const std::filesystem::path& path, const mesh::TriMesh& mesh, const std::vector<PageField>& fields,
                               const std::vector<SurfaceRing>& rings, const std::vector<Points3>& paths, const PageOptions& options) {
  PageStats st;
  const std::string page = value_map_page(mesh, fields, rings, paths, options, &st);
  core::write_file_atomically(path, page);
  return st;
}

}  // namespace hopnav::viz

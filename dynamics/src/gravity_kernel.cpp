// The portable polyhedral gravity kernel (Werner & Scheeres 1997), one field point at a time.
#include <cmath>

#include "gravity_kernel.hpp"

namespace hopnav::dynamics::detail {

void kernel_scalar(const KernelData& k, const double x[3], bool tensor, KernelSums out) {
  for (int i = 0; i < 21; ++i) out[i] = 0.0;
  for (std::size_t e = 0; e < k.edges; ++e) {
    const double ax = k.p[0][e] - x[0], ay = k.p[1][e] - x[1], az = k.p[2][e] - x[2];
    const double bx = k.q[0][e] - x[0], by = k.q[1][e] - x[1], bz = k.q[2][e] - x[2];
    const double sum = std::sqrt(ax * ax + ay * ay + az * az) + std::sqrt(bx * bx + by * by + bz * bz);
    const double len = k.length[e];
    const double den = sum - len;
    // On the edge segment itself the limit of L_e·E_e r_e is 0 (E_e r_e vanishes like the
    // distance, L_e grows like its logarithm).
    if (!(den > 1e-15 * sum)) continue;
    const double L = std::log((sum + len) / den);
    const double exx = k.e[0][e], eyy = k.e[1][e], ezz = k.e[2][e], exy = k.e[3][e], exz = k.e[4][e], eyz = k.e[5][e];
    const double rx = exx * ax + exy * ay + exz * az;
    const double ry = exy * ax + eyy * ay + eyz * az;
    const double rz = exz * ax + eyz * ay + ezz * az;
    out[0] += L * (ax * rx + ay * ry + az * rz);
    out[1] += L * rx;
    out[2] += L * ry;
    out[3] += L * rz;
    if (tensor) {
      out[9] += L * exx;
      out[10] += L * eyy;
      out[11] += L * ezz;
      out[12] += L * exy;
      out[13] += L * exz;
      out[14] += L * eyz;
    }
  }
  for (std::size_t f = 0; f < k.faces; ++f) {
    const double ax = k.v[0][f] - x[0], ay = k.v[1][f] - x[1], az = k.v[2][f] - x[2];
    const double bx = k.v[3][f] - x[0], by = k.v[4][f] - x[1], bz = k.v[5][f] - x[2];
    const double cx = k.v[6][f] - x[0], cy = k.v[7][f] - x[1], cz = k.v[8][f] - x[2];
    const double da = std::sqrt(ax * ax + ay * ay + az * az);
    const double db = std::sqrt(bx * bx + by * by + bz * bz);
    const double dc = std::sqrt(cx * cx + cy * cy + cz * cz);
    const double num = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx);
    const double den = da * db * dc + da * (bx * cx + by * cy + bz * cz) + db * (cx * ax + cy * ay + cz * az) +
                       dc * (ax * bx + ay * by + az * bz);
    // In the face's own plane the face subtends no solid angle (the mean of its ±2π limits).
    const double omega = std::abs(num) <= 1e-14 * da * db * dc ? 0.0 : 2.0 * std::atan2(num, den);
    const double nx = k.n[0][f], ny = k.n[1][f], nz = k.n[2][f];
    const double h = nx * ax + ny * ay + nz * az;
    out[4] += omega * h * h;
    out[5] += omega * h * nx;
    out[6] += omega * h * ny;
    out[7] += omega * h * nz;
    out[8] += omega;
    if (tensor) {
      out[15] += omega * nx * nx;
      out[16] += omega * ny * ny;
      out[17] += omega * nz * nz;
      out[18] += omega * nx * ny;
      out[19] += omega * nx * nz;
      out[20] += omega * ny * nz;
    }
  }
}

void patch_scalar(const double* values, std::size_t faces, const double x[3], double out[4]) {
  auto at = [&](int a, std::size_t f) { return values[static_cast<std::size_t>(a) * faces + f]; };
  double u = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
  for (std::size_t f = 0; f < faces; ++f) {
    double r[3][3], d[3];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) r[k][c] = at(3 * k + c, f) - x[c];
      d[k] = std::sqrt(r[k][0] * r[k][0] + r[k][1] * r[k][1] + r[k][2] * r[k][2]);
    }
    auto dot = [](const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
    const double cross[3] = {r[1][1] * r[2][2] - r[1][2] * r[2][1], r[1][2] * r[2][0] - r[1][0] * r[2][2],
                             r[1][0] * r[2][1] - r[1][1] * r[2][0]};
    const double num = dot(r[0], cross);
    const double dabc = d[0] * d[1] * d[2];
    const double den = dabc + d[0] * dot(r[1], r[2]) + d[1] * dot(r[2], r[0]) + d[2] * dot(r[0], r[1]);
    const double omega = std::abs(num) <= 1e-14 * dabc ? 0.0 : 2.0 * std::atan2(num, den);
    const double n[3] = {at(9, f), at(10, f), at(11, f)};
    const double h = dot(n, r[0]);
    double phi = -h * omega;  // single-layer potential Φ_f
    double dphi[3] = {omega * n[0], omega * n[1], omega * n[2]};
    for (int k = 0; k < 3; ++k) {
      const double sum = d[k] + d[(k + 1) % 3];
      const double len = at(21 + k, f);
      if (!(sum - len > 1e-15 * sum)) continue;
      const double L = std::log((sum + len) / (sum - len));
      const double m[3] = {at(12 + 3 * k, f), at(13 + 3 * k, f), at(14 + 3 * k, f)};
      phi += dot(m, r[k]) * L;
      for (int c = 0; c < 3; ++c) dphi[c] -= m[c] * L;
    }
    u += h * phi;
    gx += -phi * n[0] + h * dphi[0];
    gy += -phi * n[1] + h * dphi[1];
    gz += -phi * n[2] + h * dphi[2];
  }
  out[0] = u;
  out[1] = gx;
  out[2] = gy;
  out[3] = gz;
}

}  // namespace hopnav::dynamics::detail

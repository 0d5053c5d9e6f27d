// The AVX-512 polyhedral gravity kernel: the AVX2 kernel's arithmetic, eight faces (edges) per
// step, with glibc's 8-wide vector log and atan2 (libmvec). Compiled with -mavx512f for this file
// only and chosen at run time where the CPU has it (the cached field's build is this loop: about
// 1.2e10 face terms for a 49k-face body). Results agree with the other kernels to a few ulp per
// term; a given machine always takes the same path, so runs are reproducible.
#include <immintrin.h>

#include <algorithm>
#include <vector>

// GCC 12 flags the deliberately undefined pass-through operand of its own AVX-512 intrinsics
// (_mm512_undefined_pd inside _mm512_sqrt_pd) as maybe-uninitialized once they are inlined here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "gravity_kernel.hpp"

extern "C" __m512d _ZGVeN8v_log(__m512d);
extern "C" __m512d _ZGVeN8vv_atan2(__m512d, __m512d);

namespace hopnav::dynamics::detail {

bool avx512_available() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
}

namespace {

__m512d norm(__m512d x, __m512d y, __m512d z) {
  return _mm512_sqrt_pd(_mm512_fmadd_pd(x, x, _mm512_fmadd_pd(y, y, _mm512_mul_pd(z, z))));
}

__m512d dot(__m512d ax, __m512d ay, __m512d az, __m512d bx, __m512d by, __m512d bz) {
  return _mm512_fmadd_pd(ax, bx, _mm512_fmadd_pd(ay, by, _mm512_mul_pd(az, bz)));
}

/// The eight lanes summed in a fixed pairwise order, like the AVX2 kernel's.
double reduce(__m512d v) {
  alignas(64) double t[8];
  _mm512_store_pd(t, v);
  return ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]));
}

// Edges [begin, end) and faces [begin, end) of the padded arrays (multiples of eight; padding
// contributes exactly zero), added lane by lane to `sums` (21 × 8 lanes, the KernelSums order). Split
// so that many points can share one cache-resident block of the arrays: each lane still adds its
// terms in array order, so the result is the same, bit for bit, however the ranges are cut.
void edges_avx512(const KernelData& k, const double x[3], bool tensor, std::size_t begin, std::size_t end, double* sums) {
  const __m512d px = _mm512_set1_pd(x[0]), py = _mm512_set1_pd(x[1]), pz = _mm512_set1_pd(x[2]);
  const __m512d one = _mm512_set1_pd(1.0);
  const __m512d tiny_edge = _mm512_set1_pd(1e-15);
  __m512d acc[21];
  for (int i = 0; i < 21; ++i) acc[i] = _mm512_loadu_pd(sums + 8 * i);
  for (std::size_t e = begin; e < end; e += 8) {
    const __m512d ax = _mm512_sub_pd(_mm512_loadu_pd(&k.p[0][e]), px);
    const __m512d ay = _mm512_sub_pd(_mm512_loadu_pd(&k.p[1][e]), py);
    const __m512d az = _mm512_sub_pd(_mm512_loadu_pd(&k.p[2][e]), pz);
    const __m512d bx = _mm512_sub_pd(_mm512_loadu_pd(&k.q[0][e]), px);
    const __m512d by = _mm512_sub_pd(_mm512_loadu_pd(&k.q[1][e]), py);
    const __m512d bz = _mm512_sub_pd(_mm512_loadu_pd(&k.q[2][e]), pz);
    const __m512d sum = _mm512_add_pd(norm(ax, ay, az), norm(bx, by, bz));
    const __m512d len = _mm512_loadu_pd(&k.length[e]);
    const __m512d den = _mm512_sub_pd(sum, len);
    // On the edge segment itself the limit of L_e·E_e r_e is 0 (see the scalar kernel).
    const __mmask8 ok = _mm512_cmp_pd_mask(den, _mm512_mul_pd(tiny_edge, sum), _CMP_GT_OQ);
    const __m512d safe_den = _mm512_mask_blend_pd(ok, one, den);
    const __m512d safe_num = _mm512_mask_blend_pd(ok, one, _mm512_add_pd(sum, len));
    const __m512d L = _mm512_maskz_mov_pd(ok, _ZGVeN8v_log(_mm512_div_pd(safe_num, safe_den)));
    const __m512d exx = _mm512_loadu_pd(&k.e[0][e]), eyy = _mm512_loadu_pd(&k.e[1][e]), ezz = _mm512_loadu_pd(&k.e[2][e]);
    const __m512d exy = _mm512_loadu_pd(&k.e[3][e]), exz = _mm512_loadu_pd(&k.e[4][e]), eyz = _mm512_loadu_pd(&k.e[5][e]);
    const __m512d rx = dot(exx, exy, exz, ax, ay, az);
    const __m512d ry = dot(exy, eyy, eyz, ax, ay, az);
    const __m512d rz = dot(exz, eyz, ezz, ax, ay, az);
    const __m512d rer = dot(ax, ay, az, rx, ry, rz);
    acc[0] = _mm512_fmadd_pd(L, rer, acc[0]);
    acc[1] = _mm512_fmadd_pd(L, rx, acc[1]);
    acc[2] = _mm512_fmadd_pd(L, ry, acc[2]);
    acc[3] = _mm512_fmadd_pd(L, rz, acc[3]);
    if (tensor) {
      acc[9] = _mm512_fmadd_pd(L, exx, acc[9]);
      acc[10] = _mm512_fmadd_pd(L, eyy, acc[10]);
      acc[11] = _mm512_fmadd_pd(L, ezz, acc[11]);
      acc[12] = _mm512_fmadd_pd(L, exy, acc[12]);
      acc[13] = _mm512_fmadd_pd(L, exz, acc[13]);
      acc[14] = _mm512_fmadd_pd(L, eyz, acc[14]);
    }
  }

  for (int i = 0; i < 21; ++i) _mm512_storeu_pd(sums + 8 * i, acc[i]);
}

void faces_avx512(const KernelData& k, const double x[3], bool tensor, std::size_t begin, std::size_t end, double* sums) {
  const __m512d px = _mm512_set1_pd(x[0]), py = _mm512_set1_pd(x[1]), pz = _mm512_set1_pd(x[2]);
  const __m512d two = _mm512_set1_pd(2.0);
  const __m512d tiny_face = _mm512_set1_pd(1e-14);
  __m512d acc[21];
  for (int i = 0; i < 21; ++i) acc[i] = _mm512_loadu_pd(sums + 8 * i);
  for (std::size_t f = begin; f < end; f += 8) {
    const __m512d ax = _mm512_sub_pd(_mm512_loadu_pd(&k.v[0][f]), px);
    const __m512d ay = _mm512_sub_pd(_mm512_loadu_pd(&k.v[1][f]), py);
    const __m512d az = _mm512_sub_pd(_mm512_loadu_pd(&k.v[2][f]), pz);
    const __m512d bx = _mm512_sub_pd(_mm512_loadu_pd(&k.v[3][f]), px);
    const __m512d by = _mm512_sub_pd(_mm512_loadu_pd(&k.v[4][f]), py);
    const __m512d bz = _mm512_sub_pd(_mm512_loadu_pd(&k.v[5][f]), pz);
    const __m512d cx = _mm512_sub_pd(_mm512_loadu_pd(&k.v[6][f]), px);
    const __m512d cy = _mm512_sub_pd(_mm512_loadu_pd(&k.v[7][f]), py);
    const __m512d cz = _mm512_sub_pd(_mm512_loadu_pd(&k.v[8][f]), pz);
    const __m512d da = norm(ax, ay, az), db = norm(bx, by, bz), dc = norm(cx, cy, cz);
    const __m512d crx = _mm512_fmsub_pd(by, cz, _mm512_mul_pd(bz, cy));
    const __m512d cry = _mm512_fmsub_pd(bz, cx, _mm512_mul_pd(bx, cz));
    const __m512d crz = _mm512_fmsub_pd(bx, cy, _mm512_mul_pd(by, cx));
    const __m512d num = dot(ax, ay, az, crx, cry, crz);
    const __m512d bc = dot(bx, by, bz, cx, cy, cz);
    const __m512d ca = dot(cx, cy, cz, ax, ay, az);
    const __m512d ab = dot(ax, ay, az, bx, by, bz);
    const __m512d dabc = _mm512_mul_pd(_mm512_mul_pd(da, db), dc);
    const __m512d den = _mm512_fmadd_pd(da, bc, _mm512_fmadd_pd(db, ca, _mm512_fmadd_pd(dc, ab, dabc)));
    // In the face's own plane the face subtends no solid angle (the mean of its ±2π limits).
    const __mmask8 off_plane = _mm512_cmp_pd_mask(_mm512_abs_pd(num), _mm512_mul_pd(tiny_face, dabc), _CMP_NLE_UQ);
    const __m512d omega = _mm512_maskz_mul_pd(off_plane, two, _ZGVeN8vv_atan2(num, den));
    const __m512d nx = _mm512_loadu_pd(&k.n[0][f]), ny = _mm512_loadu_pd(&k.n[1][f]), nz = _mm512_loadu_pd(&k.n[2][f]);
    const __m512d h = dot(nx, ny, nz, ax, ay, az);
    const __m512d oh = _mm512_mul_pd(omega, h);
    acc[4] = _mm512_fmadd_pd(oh, h, acc[4]);
    acc[5] = _mm512_fmadd_pd(oh, nx, acc[5]);
    acc[6] = _mm512_fmadd_pd(oh, ny, acc[6]);
    acc[7] = _mm512_fmadd_pd(oh, nz, acc[7]);
    acc[8] = _mm512_add_pd(omega, acc[8]);
    if (tensor) {
      const __m512d onx = _mm512_mul_pd(omega, nx), ony = _mm512_mul_pd(omega, ny);
      acc[15] = _mm512_fmadd_pd(onx, nx, acc[15]);
      acc[16] = _mm512_fmadd_pd(ony, ny, acc[16]);
      acc[17] = _mm512_fmadd_pd(_mm512_mul_pd(omega, nz), nz, acc[17]);
      acc[18] = _mm512_fmadd_pd(onx, ny, acc[18]);
      acc[19] = _mm512_fmadd_pd(onx, nz, acc[19]);
      acc[20] = _mm512_fmadd_pd(ony, nz, acc[20]);
    }
  }
  for (int i = 0; i < 21; ++i) _mm512_storeu_pd(sums + 8 * i, acc[i]);
}

}  // namespace

void kernel_avx512(const KernelData& k, const double x[3], bool tensor, KernelSums out) {
  alignas(64) double acc[21 * 8] = {};
  edges_avx512(k, x, tensor, 0, k.edges, acc);
  faces_avx512(k, x, tensor, 0, k.faces, acc);
  for (int i = 0; i < 21; ++i) out[i] = reduce(_mm512_load_pd(acc + 8 * i));
}

void kernel_avx512_many(const KernelData& k, const double* x, std::size_t count, bool tensor, KernelSums* out) {
  // Blocks of about 300 kB stay in L2 while every point of a batch passes over them: the arrays
  // (12 MB for 49k faces) stream from memory once per batch of 32 instead of once per point, which
  // is what keeps two threads from halving each other's speed.
  constexpr std::size_t kBatch = 32;
  if (count > kBatch) {
    for (std::size_t first = 0; first < count; first += kBatch) {
      kernel_avx512_many(k, x + 3 * first, std::min(kBatch, count - first), tensor, out + first);
    }
    return;
  }
  constexpr std::size_t kBlock = 3072;
  std::vector<double> acc(21 * 8 * count, 0.0);
  for (std::size_t b = 0; b < k.edges; b += kBlock) {
    for (std::size_t q = 0; q < count; ++q) edges_avx512(k, x + 3 * q, tensor, b, std::min(b + kBlock, k.edges), &acc[21 * 8 * q]);
  }
  for (std::size_t b = 0; b < k.faces; b += kBlock) {
    for (std::size_t q = 0; q < count; ++q) faces_avx512(k, x + 3 * q, tensor, b, std::min(b + kBlock, k.faces), &acc[21 * 8 * q]);
  }
  for (std::size_t q = 0; q < count; ++q) {
    for (std::size_t i = 0; i < 21; ++i) out[q][i] = reduce(_mm512_loadu_pd(&acc[8 * (21 * q + i)]));
  }
}

void patch_avx512(const double* values, std::size_t faces, const double x[3], double out[4]) {
  const __m512d p[3] = {_mm512_set1_pd(x[0]), _mm512_set1_pd(x[1]), _mm512_set1_pd(x[2])};
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), two = _mm512_set1_pd(2.0);
  const __m512d tiny_edge = _mm512_set1_pd(1e-15), tiny_face = _mm512_set1_pd(1e-14);
  __m512d u = zero, gx = zero, gy = zero, gz = zero;
  auto load = [&](int a, std::size_t f) { return _mm512_loadu_pd(values + static_cast<std::size_t>(a) * faces + f); };
  for (std::size_t f = 0; f < faces; f += 8) {
    __m512d r[3][3], d[3];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) r[k][c] = _mm512_sub_pd(load(3 * k + c, f), p[c]);
      d[k] = norm(r[k][0], r[k][1], r[k][2]);
    }
    const __m512d crx = _mm512_fmsub_pd(r[1][1], r[2][2], _mm512_mul_pd(r[1][2], r[2][1]));
    const __m512d cry = _mm512_fmsub_pd(r[1][2], r[2][0], _mm512_mul_pd(r[1][0], r[2][2]));
    const __m512d crz = _mm512_fmsub_pd(r[1][0], r[2][1], _mm512_mul_pd(r[1][1], r[2][0]));
    const __m512d num = dot(r[0][0], r[0][1], r[0][2], crx, cry, crz);
    const __m512d dabc = _mm512_mul_pd(_mm512_mul_pd(d[0], d[1]), d[2]);
    const __m512d den = _mm512_fmadd_pd(d[0], dot(r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2]),
                                        _mm512_fmadd_pd(d[1], dot(r[2][0], r[2][1], r[2][2], r[0][0], r[0][1], r[0][2]),
                                                        _mm512_fmadd_pd(d[2], dot(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2]), dabc)));
    const __mmask8 off_plane = _mm512_cmp_pd_mask(_mm512_abs_pd(num), _mm512_mul_pd(tiny_face, dabc), _CMP_NLE_UQ);
    const __m512d omega = _mm512_maskz_mul_pd(off_plane, two, _ZGVeN8vv_atan2(num, den));
    const __m512d nx = load(9, f), ny = load(10, f), nz = load(11, f);
    const __m512d h = dot(nx, ny, nz, r[0][0], r[0][1], r[0][2]);
    __m512d phi = _mm512_sub_pd(zero, _mm512_mul_pd(h, omega));  // single-layer potential Φ_f
    __m512d dx = _mm512_mul_pd(omega, nx), dy = _mm512_mul_pd(omega, ny), dz = _mm512_mul_pd(omega, nz);
    for (int k = 0; k < 3; ++k) {
      const __m512d sum = _mm512_add_pd(d[k], d[(k + 1) % 3]);
      const __m512d len = load(21 + k, f);
      const __m512d diff = _mm512_sub_pd(sum, len);
      const __mmask8 ok = _mm512_cmp_pd_mask(diff, _mm512_mul_pd(tiny_edge, sum), _CMP_GT_OQ);
      const __m512d ratio = _mm512_div_pd(_mm512_mask_blend_pd(ok, one, _mm512_add_pd(sum, len)), _mm512_mask_blend_pd(ok, one, diff));
      const __m512d L = _mm512_maskz_mov_pd(ok, _ZGVeN8v_log(ratio));
      const __m512d mx = load(12 + 3 * k, f), my = load(13 + 3 * k, f), mz = load(14 + 3 * k, f);
      phi = _mm512_fmadd_pd(dot(mx, my, mz, r[k][0], r[k][1], r[k][2]), L, phi);
      dx = _mm512_fnmadd_pd(mx, L, dx);
      dy = _mm512_fnmadd_pd(my, L, dy);
      dz = _mm512_fnmadd_pd(mz, L, dz);
    }
    u = _mm512_fmadd_pd(h, phi, u);
    gx = _mm512_fmadd_pd(h, dx, _mm512_fnmadd_pd(phi, nx, gx));
    gy = _mm512_fmadd_pd(h, dy, _mm512_fnmadd_pd(phi, ny, gy));
    gz = _mm512_fmadd_pd(h, dz, _mm512_fnmadd_pd(phi, nz, gz));
  }
  const __m512d sums[4] = {u, gx, gy, gz};
  for (int i = 0; i < 4; ++i) out[i] = reduce(sums[i]);
}

}  // namespace hopnav::dynamics::detail

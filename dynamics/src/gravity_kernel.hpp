#pragma once
// Private: the flat, face-major arrays of the polyhedral gravity kernel and its vectorized
// evaluation. Faces and edges carry their own vertex coordinates so that the loops stream memory
// with no gathers.
#include <cstddef>
#include <vector>

namespace hopnav::dynamics::detail {

struct KernelData {
  // Counts padded to a multiple of 8 with entries that contribute exactly zero (an edge of length
  // 0 has L = 0; a face with three equal vertices has ω = 0).
  std::size_t faces = 0, edges = 0;
  // Faces: vertex k coordinate c at v[3 * k + c][f]; unit normal n[c][f].
  std::vector<double> v[9];
  std::vector<double> n[3];
  // Edges: endpoints p[c][e], q[c][e], length, and the symmetric dyad (xx, yy, zz, xy, xz, yz).
  std::vector<double> p[3], q[3], length;
  std::vector<double> e[6];
};

/// Sums for one field point x: [0] Σ_e L r·E r, [1..3] Σ_e L E r, [4] Σ_f ω h², [5..7] Σ_f ω h n,
/// [8] Σ_f ω, and with `tensor` [9..14] Σ_e L E (xx yy zz xy xz yz), [15..20] Σ_f ω n nᵀ.
using KernelSums = double[21];

/// Layout of PolyhedralGravity::FacePatch: array a of patch face f at values[a * faces + f];
/// vertex k coordinate c is array 3k + c, the unit normal 9..11, the outward edge normal of edge
/// k (vertex k → k+1) 12 + 3k + c, that edge's length 21 + k. Zero-filled padding contributes 0.
constexpr int kPatchArrays = 24;

/// Σ over the patch of h_f Φ_f and its gradient (before the ½Gρ factor): out[0] U, out[1..3] ∇.
void patch_scalar(const double* values, std::size_t faces, const double x[3], double out[4]);
/// The same, eight faces per step; call only when avx512_available().
void patch_avx512(const double* values, std::size_t faces, const double x[3], double out[4]);

/// Portable (scalar) kernel.
void kernel_scalar(const KernelData& k, const double x[3], bool tensor, KernelSums out);
/// AVX2 + FMA kernel (vector log/atan2 from glibc's libmvec); call only when avx2_available().
void kernel_avx2(const KernelData& k, const double x[3], bool tensor, KernelSums out);
bool avx2_available();
/// AVX-512F kernel (8-wide libmvec log/atan2); call only when avx512_available().
void kernel_avx512(const KernelData& k, const double x[3], bool tensor, KernelSums out);
/// kernel_avx512 for `count` points (x: count × 3), the arrays read block by block for all of
/// them; out[q] equals kernel_avx512 at point q bit for bit.
void kernel_avx512_many(const KernelData& k, const double* x, std::size_t count, bool tensor, KernelSums* out);
bool avx512_available();

}  // namespace hopnav::dynamics::detail

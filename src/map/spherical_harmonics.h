// View-dependent colour by real spherical harmonics up to degree 3 (Kerbl et al. 2023, Sec. 4:
// "colour represented by spherical harmonics"), in 3DGS's basis order and signs, so a map's
// coefficients mean what the standard PLY layout (ply.h) means by them.
//
// Basis (derived from the associated Legendre functions with the Condon-Shortley phase, as
// polynomials in the unit direction d = (x, y, z); index j = l^2 + l + m, m = -l..l):
//   l = 0: Y0 = 1 / (2 sqrt(pi))
//   l = 1: -k1 y, k1 z, -k1 x                               k1 = sqrt(3 / (4 pi))
//   l = 2: a xy, -a yz, b (2z^2 - x^2 - y^2), -a xz, c (x^2 - y^2)
//          a = sqrt(15 / (4 pi)), b = sqrt(5 / (16 pi)), c = sqrt(15 / (16 pi))
//   l = 3: -e0 y (3x^2 - y^2), e1 xyz, -e2 y (4z^2 - x^2 - y^2), e3 z (2z^2 - 3x^2 - 3y^2),
//          -e2 x (4z^2 - x^2 - y^2), e5 z (x^2 - y^2), -e0 x (x^2 - 3y^2)
//          e0 = sqrt(35 / (32 pi)), e1 = sqrt(105 / (4 pi)), e2 = sqrt(21 / (32 pi)),
//          e3 = sqrt(7 / (16 pi)), e5 = sqrt(105 / (16 pi))
// (orthonormal on the unit sphere: checked by quadrature in tests/map/spherical_harmonics_test).
//
// A Gaussian's colour seen along d (world frame, from the camera centre to the mean) is, per
// channel c, colour_c = max(0, dc_c + sum_{j >= 1} rest[c K + j - 1] Y_j(d)), K = (deg+1)^2 - 1:
// dc_c is the Gaussian's colour parameter (= 0.5 + Y0 f_dc in 3DGS's terms: SH_eval + 0.5),
// `rest` its higher coefficients, channel-major (the PLY's f_rest order).
#pragma once
#include <vector>

#include "core/types.h"

namespace dkvins::map {

inline constexpr int kMaxShDegree = 3;
inline constexpr int ShCoefficients(int degree) { return (degree + 1) * (degree + 1); }
// Coefficients above band 0 per channel: 0, 3, 8, 15.
inline constexpr int ShRestPerChannel(int degree) { return ShCoefficients(degree) - 1; }

// Y_j(d) for j < ShCoefficients(degree) into Y, and with dY the gradient of each basis
// polynomial in (x, y, z) (before any normalization of d; the caller chains through it).
void ShBasis(int degree, const Vec3& d, double* Y, Vec3* dY = nullptr);

// The colours of one Gaussian along v = mean - camera centre (need not be unit): channels
// values into colour[], clamped[c] when the max(0, .) clamps. rest: channels * K values, or
// empty (all zero).
void ShColour(int degree, int channels, const double* dc, const std::vector<double>& rest, const Vec3& v,
              double* colour, bool* clamped);

// Backward of ShColour for dL/d colour (per channel): adds dL/d rest into g_rest (channels * K
// values) and returns dL/d v (through the normalization of v). The dc gradient is
// dL/d colour_c where !clamped[c] (the caller adds it).
Vec3 ShColourBackward(int degree, int channels, const std::vector<double>& rest, const Vec3& v,
                      const double* dL_dcolour, const bool* clamped, double* g_rest);

// Rotates the view-dependent colour with the world: after rest <- Rotate(R, rest), the colour
// along R d equals the old colour along d. Band 1 exactly by R acting on its 3-vector; bands 2
// and 3 by the band's rotation matrix solved by least squares from the basis at 32 fixed
// directions (exact up to rounding: each band is closed under rotation). rest as in ShColour.
void RotateSh(int degree, int channels, const Mat3& R, std::vector<double>* rest);

}  // namespace dkvins::map

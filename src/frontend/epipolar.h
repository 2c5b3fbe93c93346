// Stereo epipolar geometry on undistorted normalized coordinates.
//
// With p_C1 = R p_C0 + t (T_C1_C0 = (R, t)) the essential matrix is E = [t]x R and a correct
// match satisfies x1^T E x0 = 0 for the homogeneous normalized points x0 = (xy0, 1),
// x1 = (xy1, 1) (Hartley & Zisserman, Multiple View Geometry, eq. 9.12).
#pragma once
#include "core/lie.h"
#include "core/types.h"

namespace dkvins {

// E = [t]x R of T_C1_C0 (maps cam0 points into cam1).
Mat3 EssentialMatrix(const SE3& T_C1_C0);

// Distance of x1 to the epipolar line l = E x0 in the cam1 normalized plane, times focal_px:
// |x1^T E x0| / ||(l0, l1)|| * focal_px, i.e. pixels for a camera of that focal length.
// Returns +inf when the line is undefined (x0 on the baseline).
double EpipolarDistancePx(const Vec2& xy0, const Vec2& xy1, const Mat3& E_10, double focal_px);

// Depths (d0, d1) of the point seen at xy0 in cam0 and xy1 in cam1, with p1 = R p0 + t, by least
// squares on d1 x1 = d0 R x0 + t. False when the rays are (nearly) parallel.
bool TriangulateDepths(const Vec2& xy0, const Vec2& xy1, const Mat3& R, const Vec3& t, double* d0, double* d1);

}  // namespace dkvins

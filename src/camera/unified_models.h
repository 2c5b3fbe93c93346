// Double sphere (DS) and extended unified (EUCM) camera models, after V. Usenko, N. Demmel,
// D. Cremers, "The Double Sphere Camera Model", 3DV 2018 (eq. numbers of that paper).
// Internal to src/camera: Camera dispatches to these. Each maps a ray p = (x, y, z) in the camera
// frame (any z) to m = (mx, my), the pixel being (fx mx + cx, fy my + cy), and back.
//
//  DS   (xi, alpha):  d1 = |p|, d2 = |(x, y, xi d1 + z)|, m = (x, y) / (alpha d2 + (1 - alpha)(xi d1 + z))  (40-41)
//       projection valid for z > -w2 d1, w1 = alpha <= 0.5 ? alpha / (1 - alpha) : (1 - alpha) / alpha,
//       w2 = (w1 + xi) / sqrt(2 w1 xi + xi^2 + 1)                                                     (43-45)
//       unprojection valid for r^2 = mx^2 + my^2 <= 1 / (2 alpha - 1) when alpha > 0.5                 (47-48)
//  EUCM (alpha, beta): d = sqrt(beta (x^2 + y^2) + z^2), m = (x, y) / (alpha d + (1 - alpha) z)        (28-29)
//       projection valid for z > -w d, w as w1 above                                                  (31-32)
//       unprojection valid for r^2 <= 1 / (beta (2 alpha - 1)) when alpha > 0.5                        (34-36)
// Parameters: DS 0 <= alpha < 1, -1 < xi < 1; EUCM 0 <= alpha < 1, beta > 0.
#pragma once
#include <string>

#include "core/types.h"

namespace dkvins::camera_models {

// Ray -> m; J = d m / d p. False outside the valid projection region (or for a zero ray).
bool DoubleSphereProject(double xi, double alpha, const Vec3& p, Vec2* m, Mat23* J);
// m -> unit bearing. False outside the valid unprojection radius.
bool DoubleSphereUnproject(double xi, double alpha, const Vec2& m, Vec3* bearing);
std::string DoubleSphereCheck(double xi, double alpha);  // "" if the parameters are valid

bool ExtendedUnifiedProject(double alpha, double beta, const Vec3& p, Vec2* m, Mat23* J);
bool ExtendedUnifiedUnproject(double alpha, double beta, const Vec2& m, Vec3* bearing);
std::string ExtendedUnifiedCheck(double alpha, double beta);

// w of the projection condition z > -w d shared by both models (w1 of the DS paper).
inline double UnifiedW(double alpha) { return alpha <= 0.5 ? alpha / (1.0 - alpha) : (1.0 - alpha) / alpha; }

}  // namespace dkvins::camera_models

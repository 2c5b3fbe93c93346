#include "sim/sim_cameras.h"

#include "core/error.h"
#include "io/euroc_calibration.h"

namespace dkvins::sim {
namespace {

CameraIntrinsics TumVi(double fx, double fy, double cx, double cy, DistortionModel model, std::vector<double> c) {
  CameraIntrinsics k;
  k.width = k.height = 512;
  k.fx = fx;
  k.fy = fy;
  k.cx = cx;
  k.cy = cy;
  k.distortion = model;
  k.coeffs = std::move(c);
  return k;
}

// cam0, cam1 intrinsics of the TUM-VI 512 rig in the given model.
std::pair<CameraIntrinsics, CameraIntrinsics> TumViIntrinsics(SimCamera camera) {
  switch (camera) {
    case SimCamera::kKannalaBrandt:
      return {TumVi(190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504,
                    DistortionModel::kEquidistant,
                    {0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182}),
              TumVi(190.44236969414825, 190.4344384721956, 252.59949716835982, 254.91723064636983,
                    DistortionModel::kEquidistant,
                    {0.0034003170790442797, 0.001766278153469831, -0.00266312569781606, 0.0003299517423931039})};
    case SimCamera::kDoubleSphere:
      return {TumVi(158.28600034966977, 158.2743455478755, 254.96116578191653, 256.8894394501779,
                    DistortionModel::kDoubleSphere, {-0.17213086034353243, 0.5931177593944744}),
              TumVi(157.91830144176308, 157.8901286125632, 252.56547609702952, 255.02489416194655,
                    DistortionModel::kDoubleSphere, {-0.17114780716007857, 0.5925543396658507})};
    case SimCamera::kExtendedUnified:
      return {TumVi(191.14799836282189, 191.13150963902818, 254.9585771534443, 256.88154645599448,
                    DistortionModel::kExtendedUnified, {0.6291060881178562, 1.0418067381860868}),
              TumVi(190.47905769226574, 190.44567561523215, 252.55882115024332, 255.02104780344698,
                    DistortionModel::kExtendedUnified, {0.6281040684983363, 1.041250259119081})};
    case SimCamera::kRadtan:
      break;
  }
  throw ConfigError("TumViIntrinsics: not a fisheye rig");
}

}  // namespace

SimCamera ParseSimCamera(const std::string& name) {
  if (name == "radtan") return SimCamera::kRadtan;
  if (name == "kb4") return SimCamera::kKannalaBrandt;
  if (name == "ds") return SimCamera::kDoubleSphere;
  if (name == "eucm") return SimCamera::kExtendedUnified;
  throw ConfigError("--camera: unknown camera model '" + name + "' (expected radtan, kb4, ds or eucm)");
}

std::string ToString(SimCamera camera) {
  switch (camera) {
    case SimCamera::kRadtan:
      return "radtan";
    case SimCamera::kKannalaBrandt:
      return "kb4";
    case SimCamera::kDoubleSphere:
      return "ds";
    case SimCamera::kExtendedUnified:
      return "eucm";
  }
  return "radtan";
}

std::vector<CameraCalibration> SimStereoRig(SimCamera camera) {
  std::vector<CameraCalibration> rig = io::EurocStereoRig();
  if (camera == SimCamera::kRadtan) return rig;
  const auto [k0, k1] = TumViIntrinsics(camera);
  rig[0].camera = Camera(k0);
  rig[1].camera = Camera(k1);
  return rig;
}

}  // namespace dkvins::sim

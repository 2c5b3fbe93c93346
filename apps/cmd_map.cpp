// dkvins map: a dense Gaussian-splat map from a finished run's keyframes (issue 21).
//   dkvins map --run OUT --dataset DIR [--poses estimated|ground-truth] -> OUT/map.ply, OUT/map_report.json
//   dkvins map render --run OUT --pose "tx ty tz qx qy qz qw" | --time T --png FILE
// Frames: the run's keyframes are the training views, except every --held-out-every'th frame of
// the dataset, which is never trained on and gives the held-out PSNR/SSIM. Images are rectified
// (cam0/cam1) and scaled by --scale; the rectified left camera is the map's camera.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "command_registry.h"
#include "core/elapsed.h"
#include "core/error.h"
#include "core/log.h"
#include "core/sample_stats.h"
#include "io/euroc_dataset.h"
#include "io/trajectory_io.h"
#include "map/depth_render.h"
#include "map/map_builder.h"
#include "map/ply.h"
#include "map/rasterizer.h"
#include "map/stereo_rectify.h"
#include "pipeline/frame_source.h"
#include "pipeline/stage_stats.h"
#include "sim/depth_truth.h"
#include "sim/scene.h"

namespace dkvins::app {
namespace {

namespace fs = std::filesystem;

struct MapArgs {
  std::string run, dataset, poses = "auto", out;
  double scale = 0.5, lr_colour = map::TrainOptions{}.lr_colour, lr_log_scale = map::TrainOptions{}.lr_log_scale;
  // 0.1 px^2, not 3DGS's 0.3: the simulator's texture has detail at the pixel scale (docs/map.md).
  double dilation = 0.1, seed_size = map::SeedOptions{}.size_factor;
  // Defaults: the half-resolution recipe of docs/map.md (sim `easy` 40 s: 25.23 dB in 6.4 min at SH
  // degree 0, 25.76 dB at the default degree 3).
  int held_out_every = 8, iterations = 1500, threads = 2, grid_step = 3, keyframe_stride = 4, compare_frame = -1;
  int max_frames = 0;  // 0: all
  // View-dependent colour (spherical_harmonics.h): degree 3 (docs/map.md: +0.53 / +0.51 dB held
  // out on `easy` seeds 1 / 2 against degree 0, for ~7 % more time and ~150 MiB).
  int sh_degree = 3, sh_band_every = map::TrainOptions{}.sh_band_every;
  double lr_sh_rest = map::TrainOptions{}.lr_sh_rest;
  int loop_refine = 100;  // iterations after moving the map to the loop-corrected poses
  bool loop_control = false;  // also the same iterations without the loop correction (a copy)
  // auto | seed | observers (loop_deformation.h); auto: observers with pose refinement (the
  // refined map tears under the seeding rule, docs/map.md round 7), seed without.
  std::string loop_deform = "auto";
  bool loop_compare = false;  // also the other deformation rule (a copy)
  int loop_blend_rounds = 3;  // observers rule: 3 rounds kept the revisited PSNR on `loop` (1: -0.16 dB)
  long sim_seed = -1;  // >= 0: the dataset is `dkvins sim --seed N`: depth error against its scene
  size_t max_gaussians = map::DensifyOptions{}.max_gaussians;
  // Keyframe pose refinement: auto = on with --poses estimated, off with ground truth.
  std::string refine_poses = "auto";
  double lr_pose_translation = map::PoseRefineOptions{}.lr_translation;
  double lr_pose_rotation = map::PoseRefineOptions{}.lr_rotation;
  double pose_prior_weight = map::PoseRefineOptions{}.prior_weight;
  int held_out_pose_iterations = 0;  // test-time pose fit of the held-out frames (map frozen)
};

struct RenderArgs {
  std::string run, pose, png;
  double time = -1;
};

// Pose at t by linear / spherical interpolation between the bracketing samples (false outside).
bool PoseAt(const Trajectory& traj, Timestamp t, SE3* T) {
  const auto it = std::lower_bound(traj.begin(), traj.end(), t, [](const StampedPose& p, Timestamp v) { return p.t < v; });
  if (it == traj.end()) return false;
  if (it->t == t) {
    *T = it->T_W_B;
    return true;
  }
  if (it == traj.begin()) return false;
  const StampedPose& a = *(it - 1);
  const StampedPose& b = *it;
  if (b.t - a.t > 200'000'000) return false;  // no pose within 0.2 s
  const double s = double(t - a.t) / double(b.t - a.t);
  *T = SE3(a.T_W_B.so3().slerp(s, b.T_W_B.so3()), (1 - s) * a.T_W_B.t() + s * b.T_W_B.t());
  return true;
}

Trajectory ReadPoses(const MapArgs& a, const io::EurocDataset& ds, const std::string& file) {
  if (a.poses == "ground-truth") {
    if (ds.ground_truth().empty()) throw DataError(a.dataset + ": no ground truth for --poses ground-truth");
    return io::ToTrajectory(ds.ground_truth());
  }
  const std::string path = (fs::path(a.run) / file).string();
  if (!fs::exists(path)) throw DataError(path + ": missing (is --run the --out folder of a finished `dkvins run`?)");
  return io::ReadTumTrajectory(path);
}

std::vector<map::MapFrame> LoadFrames(const MapArgs& a, const io::EurocDataset& ds, const map::StereoRectifier& rect) {
  const std::string kf_path = (fs::path(a.run) / "keyframes.tum").string();
  if (!fs::exists(kf_path)) throw DataError(kf_path + ": missing (is --run the --out folder of a finished `dkvins run`?)");
  std::set<Timestamp> keyframes;
  for (const StampedPose& p : io::ReadTumTrajectory(kf_path)) keyframes.insert(p.t);
  const Trajectory poses = ReadPoses(a, ds, a.poses == "loop-corrected" ? "trajectory_loop.tum" : "trajectory.tum");
  std::vector<map::MapFrame> frames;
  int trained = 0, keyframe_index = -1;
  const auto& refs = ds.frames();
  const size_t count = a.max_frames > 0 ? std::min<size_t>(refs.size(), a.max_frames) : refs.size();
  for (size_t i = 0; i < count; ++i) {
    const bool held_out = a.held_out_every > 0 && i % a.held_out_every == 0;
    // Keyframe stamps are written in seconds: match within 1 ms.
    const auto kf = keyframes.lower_bound(refs[i].t - 1'000'000);
    const bool is_keyframe = kf != keyframes.end() && std::llabs(*kf - refs[i].t) <= 1'000'000;
    if (!held_out && !is_keyframe) continue;
    if (!held_out && ++keyframe_index % a.keyframe_stride != 0) continue;
    SE3 T_W_B;
    if (!PoseAt(poses, refs[i].t, &T_W_B)) continue;
    cv::Mat left, right;
    if (!refs[i].has_right || !ds.LoadImages(refs[i], &left, &right)) continue;
    map::MapFrame f;
    f.t = refs[i].t;
    f.T_W_C = T_W_B * rect.T_B_C;
    f.held_out = held_out;
    map::RectifyPair(rect, left, right, &f.left, &f.right);
    f.image = map::ImageFromMat(f.left);
    if (held_out) f.right.release();
    trained += held_out ? 0 : 1;
    frames.push_back(std::move(f));
  }
  if (trained == 0) throw DataError(a.run + ": no keyframe of keyframes.tum matches a stereo frame of " + a.dataset);
  return frames;
}

nlohmann::json MetricsJson(const map::ImageMetrics& m) {
  return {{"frames", m.frames}, {"psnr_db", m.psnr}, {"ssim", m.ssim}};
}

// Real image | rendered image | 4 x their absolute difference, side by side, for the docs.
void WriteComparison(const std::string& path, const map::GaussianSet& set, const map::MapFrame& f,
                     const map::Pinhole& k, const map::RasterOptions& o) {
  map::View v;
  v.pinhole = k;
  v.T_C_W = f.T_W_C.Inverse();
  const cv::Mat rendered = map::MatFromImage(map::Render(set, v, o).image);
  cv::Mat error, both;  // |real - render| x 4, so that a 16-level error is a visible 64
  cv::absdiff(f.left, rendered, error);
  error.convertTo(error, CV_8U, 4.0);
  cv::hconcat(std::vector<cv::Mat>{f.left, rendered, error}, both);
  if (!cv::imwrite(path, both)) throw DataError(path + ": cannot write PNG");
}

// Depth error of the map on the held-out frames against the simulated scene's true depth
// (`dkvins sim --seed a.sim_seed`): the map is rendered at each frame's pose in the map's frame
// (estimated or true), the truth is ray-cast from the ground-truth pose; camera-frame depths of
// the two are comparable whatever the map's world frame. Medians over frames of each frame's median.
nlohmann::json HeldOutDepthError(const MapArgs& a, const io::EurocDataset& ds, const map::StereoRectifier& rect,
                                 const std::vector<map::MapFrame>& frames, const map::GaussianSet& set,
                                 const map::RasterOptions& raster) {
  const Trajectory gt = io::ToTrajectory(ds.ground_truth());
  if (gt.empty()) throw DataError(a.dataset + ": --sim-seed needs the dataset's ground truth");
  const sim::Scene scene = sim::Scene::MakeRoom(static_cast<std::uint32_t>(a.sim_seed));
  const map::Pinhole& k = rect.pinhole;
  std::vector<double> abs_m, rel, coverage;
  for (const map::MapFrame& f : frames) {
    SE3 T_W_B;
    if (!f.held_out || !PoseAt(gt, f.t, &T_W_B)) continue;
    const std::vector<double> truth =
        sim::TrueDepth(scene, {k.fx, k.fy, k.cx, k.cy, k.width, k.height}, T_W_B * rect.T_B_C);
    map::View v;
    v.pinhole = k;
    v.T_C_W = f.T_W_C.Inverse();
    const map::DepthError e = map::CompareDepth(map::RenderDepth(set, v, raster), truth);
    if (e.pixels == 0) continue;
    abs_m.push_back(e.median_abs_m);
    rel.push_back(e.median_rel);
    coverage.push_back(e.coverage);
  }
  return {{"frames", abs_m.size()}, {"sim_seed", a.sim_seed}, {"median_abs_m", Median(abs_m)},
          {"median_rel", Median(rel)}, {"median_coverage", Median(coverage)},
          {"what", "per held-out frame: median |rendered depth - true depth| over pixels with both (rendered: "
                   "accumulated opacity >= 0.5); then the median over frames"}};
}

// A run with loop closure wrote trajectory_loop.tum: the loop-corrected keyframe poses are the
// better estimate, so the map (trained on the odometry poses, refined or not) moves to them: each
// splat with the keyframe that seeded it, by D_k = T_W_C_loop_k T_W_C_map_k^-1 from the keyframe's
// pose in the map (its refined pose with refinement on: the refinement's correction is replaced by
// the loop's, not added to it), then a short refinement from the corrected poses. PSNR on the
// revisited held-out frames before the correction, after moving and after the refinement; with
// --loop-control also after the same refinement without the correction (on a copy).
nlohmann::json ApplyLoopCorrection(const MapArgs& a, const map::StereoRectifier& rect, const map::MapBuildOptions& o,
                                   std::vector<map::MapFrame>* frames, map::MapBuildResult* r) {
  const Trajectory loop = io::ReadTumTrajectory((fs::path(a.run) / "trajectory_loop.tum").string());
  std::vector<SE3> corrected, unchanged;
  double max_shift = 0;
  for (const map::MapFrame& f : *frames) {
    SE3 T_W_B;
    unchanged.push_back(f.T_W_C);
    corrected.push_back(PoseAt(loop, f.t, &T_W_B) ? T_W_B * rect.T_B_C : f.T_W_C);
    if (!f.held_out) max_shift = std::max(max_shift, (corrected.back().t() - f.T_W_C.t()).norm());
  }
  if (max_shift < 1e-3) {  // no loop closed: the corrected poses are the map's
    spdlog::info("map: trajectory_loop.tum moves no keyframe by 1 mm or more: no loop correction");
    return {{"applied", false}, {"max_pose_shift_m", max_shift}};
  }
  const std::vector<int> revisited = map::RevisitedHeldOut(*frames);
  nlohmann::json j = {{"applied", true}, {"max_pose_shift_m", max_shift}, {"refine_iterations", a.loop_refine},
                      {"revisited_held_out_frames", revisited.size()}};
  if (a.loop_control) {  // the same refinement without the correction: what the extra iterations alone give
    std::vector<map::MapFrame> frames_copy = *frames;
    map::MapBuildResult r_copy = *r;
    const map::LoopCorrectionResult c =
        map::CorrectForLoop(unchanged, revisited, a.loop_refine, rect.pinhole, o, &frames_copy, &r_copy);
    j["control_refined_without_correction"] = MetricsJson(c.refined);
    spdlog::info("map: control: {} refinement iterations without the loop correction: revisited held-out {:.2f} -> "
                 "{:.2f} dB", a.loop_refine, c.before.psnr, c.refined.psnr);
  }
  if (a.loop_compare) {  // the other deformation rule, on a copy
    std::vector<map::MapFrame> frames_copy = *frames;
    map::MapBuildResult r_copy = *r;
    map::MapBuildOptions other = o;
    const bool observers = o.loop_deformation == map::LoopDeformation::kObservers;
    other.loop_deformation = observers ? map::LoopDeformation::kSeedKeyframe : map::LoopDeformation::kObservers;
    const map::LoopCorrectionResult c =
        map::CorrectForLoop(corrected, revisited, a.loop_refine, rect.pinhole, other, &frames_copy, &r_copy);
    j["other_deformation"] = {{"deformation", observers ? "seed" : "observers"}, {"deformed", MetricsJson(c.deformed)},
                              {"refined", MetricsJson(c.refined)}, {"seconds", c.seconds}};
    spdlog::info("map: the other deformation rule ({}): revisited held-out {:.2f} -> {:.2f} (moved) -> {:.2f} dB",
                 observers ? "seed" : "observers", c.before.psnr, c.deformed.psnr, c.refined.psnr);
  }
  const map::LoopCorrectionResult lc = map::CorrectForLoop(corrected, revisited, a.loop_refine, rect.pinhole, o, frames, r);
  spdlog::info("map: loop correction moved {} Gaussians (keyframes up to {:.3f} m); revisited held-out PSNR {:.2f} -> "
               "{:.2f} (moved) -> {:.2f} dB (refined, {} iterations)",
               lc.moved, max_shift, lc.before.psnr, lc.deformed.psnr, lc.refined.psnr, a.loop_refine);
  j["moved_gaussians"] = lc.moved;
  const bool observers = o.loop_deformation == map::LoopDeformation::kObservers;
  j["deformation"] = observers ? "observers" : "seed";
  if (observers) j["blend_rounds"] = o.loop_blend_rounds;
  j["before"] = MetricsJson(lc.before);
  j["deformed"] = MetricsJson(lc.deformed);
  j["refined"] = MetricsJson(lc.refined);
  j["seconds"] = lc.seconds;
  j["what"] = "revisited: held-out frames within 0.5 m of the camera 10 s or more earlier; before: the map's poses "
              "(odometry, refined with pose refinement on); deformed: splats and keyframes moved to the "
              "loop-corrected poses, held-out frames with the interpolated correction; refined: after the short "
              "refinement (poses refined again from the loop-corrected ones when pose refinement is on)";
  return j;
}

// Body poses T_W_B of the frames at the map's poses (refined keyframes, scored held-out frames;
// after a loop correction the corrected ones), for `map render --pose`.
void WriteMapPoses(const std::string& path, const std::vector<map::MapFrame>& frames, const SE3& T_B_C) {
  Trajectory traj;
  for (const map::MapFrame& f : frames) traj.push_back({f.t, f.T_W_C * T_B_C.Inverse()});
  io::WriteTumTrajectory(path, traj);
}

nlohmann::json PoseRefinementJson(const map::MapBuildOptions& o, const map::MapBuildResult& r) {
  const map::PoseRefineOptions& p = o.train.pose;
  nlohmann::json j = {{"enabled", p.enabled}};
  if (!p.enabled) return j;
  auto max_of = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
  j["lr_translation_m"] = p.lr_translation;
  j["lr_rotation_rad"] = p.lr_rotation;
  j["final_lr_fraction"] = p.final_lr_fraction;
  j["prior_weight"] = p.prior_weight;
  j["prior_sigma_m_rad"] = {p.prior_translation_m, p.prior_rotation_rad};
  j["start_iteration"] = p.start_iteration;
  j["keyframe_correction_m"] = {{"median", Median(r.correction_m)}, {"max", max_of(r.correction_m)}};
  j["keyframe_correction_deg"] = {{"median", Median(r.correction_deg)}, {"max", max_of(r.correction_deg)}};
  j["held_out_at_vio_poses"] = MetricsJson(r.held_out_vio);
  j["held_out_interpolated"] = MetricsJson(r.held_out_interpolated);
  j["held_out_vio_frame_psnr_db"] = r.held_out_vio.frame_psnr;
  j["held_out_pose_iterations"] = o.held_out_pose_iterations;
  if (o.held_out_pose_iterations > 0) j["held_out_fitted"] = MetricsJson(r.held_out_fitted);
  j["what"] = "keyframe poses refined in training (left se(3) correction, Adam, prior towards the VIO pose); held-out "
              "frames: the refined keyframes' world-frame correction interpolated in time (interpolated), then a "
              "pose-only fit of each held-out frame to its image with the map frozen (fitted, if iterations > 0)";
  return j;
}

// --poses auto: the loop-corrected poses where the run has them (the better estimate; training on
// them scores higher on the revisited frames of `loop` than moving a map trained on the odometry,
// docs/map.md), else the odometry.
MapArgs ResolvePoses(MapArgs a) {
  if (a.poses == "auto")
    a.poses = fs::exists(fs::path(a.run) / "trajectory_loop.tum") ? "loop-corrected" : "estimated";
  return a;
}

int RunBuild(const MapArgs& a) {
  if (a.keyframe_stride < 1 || a.held_out_every < 0 || !(a.scale > 0 && a.scale <= 1) || a.iterations < 0 ||
      a.held_out_pose_iterations < 0)
    throw ConfigError("dkvins map: need --keyframe-stride >= 1, --held-out-every >= 0, 0 < --scale <= 1, "
                      "--iterations >= 0, --held-out-pose-iterations >= 0");
  if (a.poses != "estimated" && a.poses != "loop-corrected" && a.poses != "ground-truth")
    throw ConfigError("--poses must be 'auto', 'estimated', 'loop-corrected' or 'ground-truth', not '" + a.poses + "'");
  if (a.loop_deform != "auto" && a.loop_deform != "seed" && a.loop_deform != "observers")
    throw ConfigError("--loop-deform must be 'auto', 'seed' or 'observers', not '" + a.loop_deform + "'");
  if (a.refine_poses != "auto" && a.refine_poses != "on" && a.refine_poses != "off")
    throw ConfigError("--refine-poses must be 'auto', 'on' or 'off', not '" + a.refine_poses + "'");
  const auto t0 = std::chrono::steady_clock::now();
  const std::string out = a.out.empty() ? a.run : a.out;
  fs::create_directories(out);
  const io::EurocDataset ds = pipeline::OpenImageDataset(a.dataset);  // EuRoC, TUM-VI or UZH-FPV folder
  if (!ds.is_stereo()) throw DataError(a.dataset + ": the map needs a stereo pair (cam0 and cam1) for seeding");
  const map::StereoRectifier rect = map::MakeStereoRectifier(ds.cameras()[0], ds.cameras()[1], a.scale);
  std::vector<map::MapFrame> frames = LoadFrames(a, ds, rect);
  map::MapBuildOptions o;
  o.train.iterations = a.iterations;
  o.train.densify_until = a.iterations * 2 / 3;
  o.train.raster.threads = a.threads;
  o.train.lr_colour = a.lr_colour;
  o.train.lr_log_scale = a.lr_log_scale;
  o.sh_degree = a.sh_degree;
  o.train.lr_sh_rest = a.lr_sh_rest;
  o.train.sh_band_every = a.sh_band_every;
  o.seed.grid_step = a.grid_step;
  // A depth's disparity scales with the image: the SGBM range (64 px at half resolution) follows
  // --scale, so the nearest seeded depth is the same at any resolution.
  o.seed.num_disparities = 16 * std::max(1, static_cast<int>(std::lround(8 * a.scale)));
  o.seed.size_factor = a.seed_size;
  o.train.raster.dilation = a.dilation;
  o.train.densify.max_gaussians = a.max_gaussians;
  o.train.pose.enabled = a.refine_poses == "on" || (a.refine_poses == "auto" && a.poses != "ground-truth");
  o.train.pose.lr_translation = a.lr_pose_translation;
  o.train.pose.lr_rotation = a.lr_pose_rotation;
  o.train.pose.prior_weight = a.pose_prior_weight;
  o.held_out_pose_iterations = o.train.pose.enabled ? a.held_out_pose_iterations : 0;
  o.loop_blend_rounds = a.loop_blend_rounds;
  const bool observers = a.loop_deform == "observers" || (a.loop_deform == "auto" && o.train.pose.enabled);
  o.loop_deformation = observers ? map::LoopDeformation::kObservers : map::LoopDeformation::kSeedKeyframe;
  map::MapBuildResult r = map::BuildMap(frames, rect.pinhole, rect.baseline, o, [](const std::string& s) {
    spdlog::info("map: {}", s);
  });
  for (size_t i = 0; i < frames.size(); ++i) frames[i].T_W_C = r.frame_T_W_C[i];  // the map's poses
  const std::vector<int> revisited = map::RevisitedHeldOut(frames);
  nlohmann::json loop_json;
  if (a.poses == "estimated" && a.loop_refine >= 0 && fs::exists(fs::path(a.run) / "trajectory_loop.tum"))
    loop_json = ApplyLoopCorrection(a, rect, o, &frames, &r);
  const map::ImageMetrics revisited_metrics =
      map::Evaluate(r.set, frames, revisited, rect.pinhole, r.exposure_times, r.exposures, o);
  WriteMapPoses((fs::path(out) / "map_poses.tum").string(), frames, rect.T_B_C);
  map::WritePly((fs::path(out) / "map.ply").string(), r.set);
  std::vector<const map::MapFrame*> held_out;
  for (const map::MapFrame& f : frames)
    if (f.held_out) held_out.push_back(&f);
  if (!held_out.empty()) {
    const size_t pick = a.compare_frame >= 0 ? std::min<size_t>(a.compare_frame, held_out.size() - 1) : held_out.size() / 2;
    WriteComparison((fs::path(out) / "map_heldout_compare.png").string(), r.set, *held_out[pick], rect.pinhole,
                    o.train.raster);
  }
  const double minutes = SecondsSince(t0) / 60.0;
  nlohmann::json j;
  j["run"] = a.run;
  j["dataset"] = a.dataset;
  j["poses"] = a.poses;
  j["scale"] = a.scale;
  j["camera"] = {{"fx", rect.pinhole.fx}, {"fy", rect.pinhole.fy}, {"cx", rect.pinhole.cx}, {"cy", rect.pinhole.cy},
                 {"width", rect.pinhole.width}, {"height", rect.pinhole.height}, {"baseline_m", rect.baseline}};
  const Quat q = rect.T_B_C.so3();
  j["T_B_C"] = {{"t", {rect.T_B_C.t().x(), rect.T_B_C.t().y(), rect.T_B_C.t().z()}},
                {"q_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
  j["keyframes_trained"] = static_cast<int>(std::count_if(frames.begin(), frames.end(), [](auto& f) { return !f.held_out; }));
  j["held_out_every"] = a.held_out_every;
  j["iterations"] = a.iterations;
  j["lr_colour"] = a.lr_colour;
  j["lr_log_scale"] = a.lr_log_scale;
  j["gaussians"] = r.set.size();
  j["seeded"] = r.seeded;
  j["densify"] = {{"cloned", r.densify.cloned}, {"split", r.densify.split}, {"pruned", r.densify.pruned}};
  j["scene_extent_m"] = r.scene_extent;
  j["final_loss"] = r.final_loss;
  j["held_out"] = MetricsJson(r.held_out);
  j["held_out_poses"] = r.held_out_poses;
  j["pose_refinement"] = PoseRefinementJson(o, r);
  j["training"] = MetricsJson(r.training);
  j["held_out_frame_psnr_db"] = r.held_out.frame_psnr;
  j["held_out_revisited"] = MetricsJson(revisited_metrics);  // at the final poses (after any loop correction)
  j["held_out_revisited"]["what"] = "held-out frames within 0.5 m of the camera 10 s or more earlier";
  if (loop_json.contains("before")) {  // the loop correction's own before / after on the same frames
    j["held_out_revisited"]["before_loop_correction"] = loop_json["before"];
    j["held_out_revisited"]["after_loop_correction"] = loop_json["refined"];
  }
  if (!loop_json.is_null()) j["loop_correction"] = loop_json;
  j["dilation_px2"] = a.dilation;
  j["sh_degree"] = a.sh_degree;
  if (a.sh_degree > 0) {
    j["lr_sh_rest"] = a.lr_sh_rest;
    j["sh_band_every"] = a.sh_band_every;
  }
  j["seed_size"] = a.seed_size;
  j["grid_step"] = a.grid_step;
  j["keyframe_stride"] = a.keyframe_stride;
  if (a.sim_seed >= 0) j["held_out_depth_error"] = HeldOutDepthError(a, ds, rect, frames, r.set, o.train.raster);
  j["lpips"] = "not available: LPIPS needs pretrained network weights, which are not available here";
  j["minutes"] = minutes;
  j["seed_seconds"] = r.seed_seconds;
  j["train_seconds"] = r.train_seconds;
  j["peak_memory_mib"] = PeakRssMiB();
  j["command"] = Globals().argv;
  std::ofstream((fs::path(out) / "map_report.json").string()) << j.dump(2) << "\n";
  std::cout << fmt::format("map: {} Gaussians; held-out PSNR {:.2f} dB SSIM {:.3f} ({} frames); training PSNR {:.2f} dB "
                           "SSIM {:.3f}; {:.1f} min, peak {:.0f} MiB -> {}/map.ply\n",
                           r.set.size(), r.held_out.psnr, r.held_out.ssim, r.held_out.frames, r.training.psnr,
                           r.training.ssim, minutes, PeakRssMiB(), out);
  return kExitOk;
}

SE3 ParsePose(const std::string& text) {
  std::istringstream in(text);
  double v[7];
  for (double& x : v)
    if (!(in >> x)) throw ConfigError("--pose must be 7 numbers 'tx ty tz qx qy qz qw', got '" + text + "'");
  const Quat q(v[6], v[3], v[4], v[5]);
  if (q.norm() < 1e-9) throw ConfigError("--pose: the quaternion is zero");
  return SE3(q, Vec3(v[0], v[1], v[2]));
}

int RunRender(const RenderArgs& a) {
  const fs::path report_path = fs::path(a.run) / "map_report.json";
  std::ifstream in(report_path);
  if (!in) throw DataError(report_path.string() + ": missing (run `dkvins map --run " + a.run + "` first)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw DataError(report_path.string() + ": not valid JSON: " + e.what());
  }
  map::Pinhole k;
  SE3 T_B_C;
  try {
    const auto& c = j.at("camera");
    k = {c.at("fx"), c.at("fy"), c.at("cx"), c.at("cy"), c.at("width"), c.at("height")};
    const auto& t = j.at("T_B_C").at("t");
    const auto& q = j.at("T_B_C").at("q_wxyz");
    T_B_C = SE3(Quat(q[0], q[1], q[2], q[3]), Vec3(t[0], t[1], t[2]));
  } catch (const std::exception& e) {
    throw DataError(report_path.string() + ": no camera (" + e.what() + ")");
  }
  SE3 T_W_B;
  if (!a.pose.empty()) {
    T_W_B = ParsePose(a.pose);
  } else if (a.time >= 0) {
    // The map folder, or the run it was built from (map_report.json's "run").
    std::string traj = (fs::path(a.run) / "trajectory.tum").string();
    if (!fs::exists(traj) && j.contains("run") && j["run"].is_string())
      traj = (fs::path(j["run"].get<std::string>()) / "trajectory.tum").string();
    if (!PoseAt(io::ReadTumTrajectory(traj), static_cast<Timestamp>(std::llround(a.time * 1e9)), &T_W_B))
      throw DataError(fmt::format("{}: no pose at t = {:.3f} s", traj, a.time));
  } else {
    throw ConfigError("dkvins map render: give --pose or --time");
  }
  const map::GaussianSet set = map::ReadPly((fs::path(a.run) / "map.ply").string());
  map::RasterOptions raster;  // the dilation the map was trained with (reports before it: 3DGS's 0.3)
  if (j.contains("dilation_px2") && j["dilation_px2"].is_number()) raster.dilation = j["dilation_px2"].get<double>();
  map::View v;
  v.pinhole = k;
  v.T_C_W = (T_W_B * T_B_C).Inverse();
  const cv::Mat img = map::MatFromImage(map::Render(set, v, raster).image);
  if (!cv::imwrite(a.png, img)) throw DataError(a.png + ": cannot write PNG");
  std::cout << "map render: " << set.size() << " Gaussians -> " << a.png << "\n";
  return kExitOk;
}

CommandRegistrar reg("map", [](CLI::App& app) -> std::function<int()> {
  auto* cmd = app.add_subcommand("map", "Dense Gaussian-splat map from a finished run's keyframes: OUT/map.ply, "
                                        "OUT/map_report.json; `map render` renders a pose");
  auto a = std::make_shared<MapArgs>();
  cmd->add_option("--run", a->run, "the --out folder of a finished `dkvins run` (keyframes.tum, trajectory.tum)");
  cmd->add_option("--dataset", a->dataset, "the run's EuRoC folder (stereo images)");
  cmd->add_option("--poses", a->poses, "auto (loop-corrected where the run has them, else estimated), estimated (the run's "
                  "trajectory.tum, then moved by its trajectory_loop.tum), loop-corrected (its trajectory_loop.tum) or "
                  "ground-truth (the dataset's)")->capture_default_str();
  cmd->add_option("--out", a->out, "output folder (default: --run)");
  cmd->add_option("--scale", a->scale, "image scale (0.5: half resolution)")->capture_default_str();
  cmd->add_option("--iterations", a->iterations, "optimization iterations")->capture_default_str();
  cmd->add_option("--held-out-every", a->held_out_every, "every N-th frame is held out (never trained on)")
      ->capture_default_str();
  cmd->add_option("--grid-step", a->grid_step, "pixels between stereo seeds")->capture_default_str();
  cmd->add_option("--keyframe-stride", a->keyframe_stride, "train on every N-th keyframe")->capture_default_str();
  cmd->add_option("--threads", a->threads, "rasterizer threads")->capture_default_str();
  cmd->add_option("--lr-colour", a->lr_colour, "Adam learning rate of the colours (3DGS: 0.0025 over 30k iterations)")
      ->capture_default_str();
  cmd->add_option("--lr-log-scale", a->lr_log_scale, "Adam learning rate of the log scales")->capture_default_str();
  cmd->add_option("--sh-degree", a->sh_degree, "spherical-harmonic degree of the view-dependent colour (0..3)")
      ->check(CLI::Range(0, 3))
      ->capture_default_str();
  cmd->add_option("--lr-sh-rest", a->lr_sh_rest, "Adam learning rate of the SH bands >= 1 (3DGS: colour's / 20)")
      ->capture_default_str();
  cmd->add_option("--sh-band-every", a->sh_band_every,
                  "SH band l trains from iteration l * N (3DGS: 1000 of 30k; 0: all bands from the start)")
      ->capture_default_str();
  cmd->add_option("--dilation", a->dilation, "px^2 added to every splat's 2D covariance (3DGS: 0.3)")
      ->capture_default_str();
  cmd->add_option("--seed-size", a->seed_size, "seed sigma as a fraction of its neighbours' median distance")
      ->capture_default_str();
  cmd->add_option("--max-gaussians", a->max_gaussians, "densification stops growing the set here")
      ->capture_default_str();
  cmd->add_option("--loop-refine", a->loop_refine,
                  "with the run's trajectory_loop.tum: refinement iterations after moving the map to the corrected "
                  "poses (-1: ignore the loop-corrected poses)")
      ->capture_default_str();
  cmd->add_option("--loop-deform", a->loop_deform,
                  "with a loop correction: each splat moves with its seeding keyframe (seed) or with the blend of "
                  "the keyframes that see it, each keyframe with what it sees (observers); auto: observers with pose "
                  "refinement, else seed")
      ->capture_default_str();
  cmd->add_option("--loop-blend-rounds", a->loop_blend_rounds,
                  "--loop-deform observers: smoothing rounds (splats <- their observers' keyframe blends <- their splats)")
      ->capture_default_str();
  cmd->add_flag("--loop-compare", a->loop_compare,
                "with a loop correction: also report the other --loop-deform rule (on a copy)");
  cmd->add_flag("--loop-control", a->loop_control,
                "with a loop correction: also report the same refinement iterations without it (on a copy)");
  cmd->add_option("--refine-poses", a->refine_poses,
                  "refine the keyframe poses in training: auto (with --poses estimated), on, off")
      ->capture_default_str();
  cmd->add_option("--lr-pose-translation", a->lr_pose_translation, "Adam step of the pose corrections' translation (m)")
      ->capture_default_str();
  cmd->add_option("--lr-pose-rotation", a->lr_pose_rotation, "Adam step of the pose corrections' rotation (rad)")
      ->capture_default_str();
  cmd->add_option("--pose-prior-weight", a->pose_prior_weight, "weight of the prior towards the VIO poses")
      ->capture_default_str();
  cmd->add_option("--held-out-pose-iterations", a->held_out_pose_iterations,
                  "with pose refinement: pose-only fit steps per held-out frame, map frozen (0: interpolated poses)")
      ->capture_default_str();
  cmd->add_option("--max-frames", a->max_frames, "use only the dataset's first N frames (0: all)")->capture_default_str();
  cmd->add_option("--sim-seed", a->sim_seed,
                  "the dataset is `dkvins sim --seed N`: report the held-out depth error against its true depth");
  cmd->add_option("--compare-frame", a->compare_frame,
                  "held-out frame (index among them) drawn next to its render in map_heldout_compare.png (default: the middle one)");
  auto* render = cmd->add_subcommand("render", "Render map.ply at a body pose into a PNG");
  auto r = std::make_shared<RenderArgs>();
  render->add_option("--run", r->run, "folder holding map.ply and map_report.json")->required();
  render->add_option("--pose", r->pose, "body pose T_W_B as 'tx ty tz qx qy qz qw' (the TUM order)");
  render->add_option("--time", r->time, "or: the run's trajectory.tum pose at this time (s)");
  render->add_option("--png", r->png, "output PNG")->required();
  return [cmd, render, a, r] {
    if (render->parsed()) return RunRender(*r);
    if (a->run.empty() || a->dataset.empty()) throw ConfigError("dkvins map: --run and --dataset are required");
    return RunBuild(ResolvePoses(*a));
  };
});

}  // namespace
}  // namespace dkvins::app

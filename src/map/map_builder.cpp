#include "map/map_builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/elapsed.h"
#include "core/error.h"
#include "map/rasterizer.h"
#include "map/view_pose_fit.h"

namespace dkvins::map {

std::string MapBuildOptions::Check() const {
  if (std::string e = seed.Check(); !e.empty()) return e;
  if (std::string e = train.Check(); !e.empty()) return e;
  if (!(min_scene_extent > 0)) return "min_scene_extent must be > 0";
  if (held_out_pose_iterations < 0) return "held_out_pose_iterations must be >= 0";
  if (loop_blend_rounds < 1) return "loop_blend_rounds must be >= 1";
  if (sh_degree < 0 || sh_degree > kMaxShDegree) return "sh_degree must be in [0, 3]";
  return "";
}

std::vector<int> RevisitedHeldOut(const std::vector<MapFrame>& frames) {
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) {
    if (!frames[i].held_out) continue;
    for (const MapFrame& g : frames)
      if (g.t + 10'000'000'000LL <= frames[i].t && (g.T_W_C.t() - frames[i].T_W_C.t()).norm() < 0.5) {
        out.push_back(i);
        break;
      }
  }
  return out;
}

View MakeView(const Pinhole& k, const SE3& T_W_C) {
  View v;
  v.pinhole = k;
  v.T_C_W = T_W_C.Inverse();
  return v;
}

namespace {

// 3DGS: 1.1 x the largest distance of a camera centre from their mean.
double SceneExtent(const std::vector<MapFrame>& frames, double min_extent) {
  Vec3 mean = Vec3::Zero();
  for (const MapFrame& f : frames) mean += f.T_W_C.t();
  mean /= double(std::max<size_t>(1, frames.size()));
  double r = 0;
  for (const MapFrame& f : frames) r = std::max(r, (f.T_W_C.t() - mean).norm());
  return std::max(min_extent, 1.1 * r);
}

int NearestTime(const std::vector<Timestamp>& times, Timestamp t) {
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  if (it == times.begin()) return 0;
  if (it == times.end()) return static_cast<int>(times.size()) - 1;
  const int i = static_cast<int>(it - times.begin());
  return (t - times[i - 1] <= times[i] - t) ? i - 1 : i;
}

// The trained keyframe poses into res->frame_T_W_C, the held-out frames' poses from them
// (interpolated world-frame correction, then the optional test-time fit), and the held-out
// metrics at the VIO, interpolated and fitted poses.
void ScoreHeldOut(const std::vector<MapFrame>& frames, const std::vector<int>& train, const std::vector<int>& test,
                  const Pinhole& pinhole, const MapBuildOptions& o, const Trainer& trainer, MapBuildResult* res,
                  const std::function<void(const std::string&)>& log) {
  auto score = [&](const std::vector<SE3>& poses) {
    return Evaluate(res->set, frames, test, pinhole, res->exposure_times, res->exposures, o, &poses);
  };
  res->frame_T_W_C.clear();
  for (const MapFrame& f : frames) res->frame_T_W_C.push_back(f.T_W_C);
  res->held_out_vio = score(res->frame_T_W_C);
  res->held_out = res->held_out_vio;
  if (!o.train.pose.enabled) return;
  std::vector<SE3> world_corrections;  // D_k = T_W_C_refined T_W_C_vio^-1, training keyframes in time order
  for (size_t k = 0; k < train.size(); ++k) {
    const SE3& vio = frames[train[k]].T_W_C;
    const SE3 refined = trainer.TrainedPose(static_cast<int>(k)).Inverse();
    res->frame_T_W_C[train[k]] = refined;
    world_corrections.push_back(refined * vio.Inverse());
    const SE3 local = vio.Inverse() * refined;
    res->correction_m.push_back(local.t().norm());
    res->correction_deg.push_back(Eigen::AngleAxisd(local.so3()).angle() * 180.0 / M_PI);
  }
  for (int i : test)
    res->frame_T_W_C[i] =
        InterpolateWorldCorrection(res->exposure_times, world_corrections, frames[i].t) * frames[i].T_W_C;
  res->held_out_interpolated = score(res->frame_T_W_C);
  res->held_out = res->held_out_interpolated;
  res->held_out_poses = "interpolated";
  if (o.held_out_pose_iterations == 0) return;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i : test) {
    const Exposure e = res->exposures[NearestTime(res->exposure_times, frames[i].t)];
    const View start = MakeView(pinhole, res->frame_T_W_C[i]);
    res->frame_T_W_C[i] =
        FitViewPose(res->set, start, frames[i].image, e, o.train, o.held_out_pose_iterations).Inverse();
  }
  res->held_out_fitted = score(res->frame_T_W_C);
  res->held_out = res->held_out_fitted;
  res->held_out_poses = "fitted";
  if (log)
    log(fmt::format("held-out PSNR {:.2f} dB at the VIO poses, {:.2f} interpolated, {:.2f} fitted "
                    "({} steps per frame, {:.0f} s)",
                    res->held_out_vio.psnr, res->held_out_interpolated.psnr, res->held_out_fitted.psnr,
                    o.held_out_pose_iterations, SecondsSince(t0)));
}

}  // namespace

ImageMetrics Evaluate(const GaussianSet& set, const std::vector<MapFrame>& frames, const std::vector<int>& which,
                      const Pinhole& pinhole, const std::vector<Timestamp>& exposure_times,
                      const std::vector<Exposure>& exposures, const MapBuildOptions& o, const std::vector<SE3>* T_W_C) {
  if (T_W_C && T_W_C->size() != frames.size())
    throw Error(fmt::format("map evaluation: {} poses for {} frames", T_W_C->size(), frames.size()));
  ImageMetrics m;
  for (int i : which) {
    const MapFrame& f = frames[i];
    const RenderResult r = Render(set, MakeView(pinhole, T_W_C ? (*T_W_C)[i] : f.T_W_C), o.train.raster);
    const Exposure e = exposure_times.empty() ? Exposure{} : exposures[NearestTime(exposure_times, f.t)];
    Image out = ApplyExposure(r.image, e);
    for (double& v : out.data) v = std::clamp(v, 0.0, 1.0);
    m.frame_psnr.push_back(Psnr(out, f.image));
    m.psnr += m.frame_psnr.back();
    m.ssim += Ssim(out, f.image, o.train.loss);
    ++m.frames;
  }
  if (m.frames > 0) {
    m.psnr /= m.frames;
    m.ssim /= m.frames;
  }
  return m;
}

size_t SeedKeyframe(const MapFrame& f, const Pinhole& pinhole, double baseline, int keyframe,
                    const MapBuildOptions& o, GaussianSet* set) {
  const View view = MakeView(pinhole, f.T_W_C);
  SeedInput in;
  const cv::Mat disparity = StereoDisparity(f.left, f.right, o.seed);
  RenderResult r;
  Image coverage;
  if (set->size() > 0) {
    r = Render(*set, view, o.train.raster);
    coverage = Coverage(r);
    in.rendered = &r.image;
    in.coverage = &coverage;
  }
  in.disparity = &disparity;
  in.image = &f.image;
  in.pinhole = pinhole;
  in.baseline = baseline;
  in.T_W_C = f.T_W_C;
  in.keyframe = keyframe;
  const std::vector<Gaussian> seeds = SeedFromStereo(in, o.seed);
  set->gaussians.insert(set->gaussians.end(), seeds.begin(), seeds.end());
  return seeds.size();
}

MapBuildResult BuildMap(const std::vector<MapFrame>& frames, const Pinhole& pinhole, double baseline,
                        const MapBuildOptions& o, const std::function<void(const std::string&)>& log) {
  if (const std::string err = o.Check(); !err.empty()) throw ConfigError("map options: " + err);
  MapBuildResult res;
  std::vector<int> train, test;
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) (frames[i].held_out ? test : train).push_back(i);
  if (train.empty()) throw Error("map: no training keyframes");
  res.set.channels = frames[train[0]].image.channels;
  res.set.sh_degree = o.sh_degree;

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<TrainingView> views;
  std::vector<Timestamp> exposure_times;
  for (int i : train) {
    const MapFrame& f = frames[i];
    res.seeded += SeedKeyframe(f, pinhole, baseline, static_cast<int>(views.size()), o, &res.set);
    views.push_back({MakeView(pinhole, f.T_W_C), f.image, static_cast<int>(views.size())});
    exposure_times.push_back(f.t);
  }
  res.seed_seconds = SecondsSince(t0);
  if (log) log(fmt::format("seeded {} Gaussians from {} keyframes in {:.1f} s", res.seeded, train.size(), res.seed_seconds));

  res.scene_extent = SceneExtent(frames, o.min_scene_extent);
  const auto t1 = std::chrono::steady_clock::now();
  Trainer trainer(&res.set, &views, static_cast<int>(views.size()), res.scene_extent, o.train);
  std::vector<double> recent;
  trainer.Train([&](const TrainProgress& p) {
    recent.push_back(p.loss);
    if (recent.size() > 100) recent.erase(recent.begin());
    if (log && (p.iteration % 250 == 0 || p.iteration == o.train.iterations))
      log(fmt::format("iteration {}/{}: loss {:.4f}, {} Gaussians, {:.0f} s", p.iteration, o.train.iterations, p.loss,
                      p.gaussians, SecondsSince(t1)));
  });
  res.train_seconds = SecondsSince(t1);
  for (double l : recent) res.final_loss += l / double(recent.size());
  res.densify = trainer.densify_totals();
  res.exposure_times = exposure_times;
  res.exposures = trainer.exposures();

  ScoreHeldOut(frames, train, test, pinhole, o, trainer, &res, log);
  std::vector<int> train_sample;  // every 4th training keyframe, for the training figures
  for (size_t k = 0; k < train.size(); k += 4) train_sample.push_back(train[k]);
  res.training =
      Evaluate(res.set, frames, train_sample, pinhole, exposure_times, trainer.exposures(), o, &res.frame_T_W_C);
  return res;
}

namespace {

// Frames' new poses when the training keyframes move from their poses in `frames` to
// keyframe_poses (time order): a held-out frame moves with the keyframes' world-frame correction
// D_k = T_W_C_new_k T_W_C_old_k^-1 interpolated in time (pose_refinement.h), so it keeps its
// place in the map the keyframes carry with them.
void MoveFramesWithKeyframes(const std::vector<SE3>& keyframe_poses, std::vector<MapFrame>* frames) {
  std::vector<Timestamp> times;
  std::vector<SE3> corrections;
  for (const MapFrame& f : *frames)
    if (!f.held_out) {
      corrections.push_back(keyframe_poses[times.size()] * f.T_W_C.Inverse());
      times.push_back(f.t);
    }
  if (times.empty()) return;
  size_t k = 0;
  for (MapFrame& f : *frames)
    f.T_W_C = f.held_out ? InterpolateWorldCorrection(times, corrections, f.t) * f.T_W_C : keyframe_poses[k++];
}

// The short refinement after a loop correction: no densification; with options.train.pose
// enabled the keyframe poses are refined too, from the corrected poses and with the prior
// towards them (the corrected poses are the better estimate), and the frames take the result.
void RefineAfterLoop(int iterations, const Pinhole& pinhole, const MapBuildOptions& o, std::vector<MapFrame>* frames,
                     MapBuildResult* map) {
  std::vector<TrainingView> views;
  for (const MapFrame& f : *frames)
    if (!f.held_out) views.push_back({MakeView(pinhole, f.T_W_C), f.image, static_cast<int>(views.size())});
  if (views.empty() || iterations <= 0) return;
  TrainOptions refine = o.train;
  refine.iterations = iterations;
  refine.densify_from = iterations + 1;  // only settle what moved
  // Fresh Adam moments take ~lr-sized steps at first: at the training's initial rates they kick
  // a trained map (measured on `loop`: 100 such iterations without any correction took the
  // revisited held-out frames from 25.88 to 23.44 dB). So the rates go on where training ended:
  // mean and poses at their final values, the rest at a tenth.
  refine.lr_mean_init = 10 * refine.lr_mean_final;
  for (double* lr :
       {&refine.lr_log_scale, &refine.lr_rotation, &refine.lr_opacity, &refine.lr_colour, &refine.lr_sh_rest,
        &refine.lr_exposure})
    *lr *= 0.1;
  refine.sh_band_every = 0;  // every band was trained already
  refine.pose.lr_translation *= refine.pose.final_lr_fraction;
  refine.pose.lr_rotation *= refine.pose.final_lr_fraction;
  refine.pose.final_lr_fraction = 1;
  refine.pose.start_iteration = 0;  // the map is already trained
  Trainer trainer(&map->set, &views, static_cast<int>(views.size()), map->scene_extent, refine);
  trainer.SetExposures(map->exposures);
  trainer.Train();
  map->exposures = trainer.exposures();
  if (!refine.pose.enabled) return;
  std::vector<SE3> refined;
  for (size_t k = 0; k < views.size(); ++k) refined.push_back(trainer.TrainedPose(static_cast<int>(k)).Inverse());
  MoveFramesWithKeyframes(refined, frames);
}

}  // namespace

LoopCorrectionResult CorrectForLoop(const std::vector<SE3>& corrected, const std::vector<int>& evaluate,
                                    int refine_iterations, const Pinhole& pinhole, const MapBuildOptions& o,
                                    std::vector<MapFrame>* frames, MapBuildResult* map) {
  if (corrected.size() != frames->size())
    throw Error(fmt::format("map loop correction: {} corrected poses for {} frames", corrected.size(), frames->size()));
  const auto t0 = std::chrono::steady_clock::now();
  LoopCorrectionResult res;
  auto score = [&] { return Evaluate(map->set, *frames, evaluate, pinhole, map->exposure_times, map->exposures, o); };
  res.before = score();
  std::vector<SE3> old_train, new_train;  // seed_keyframe indexes the training keyframes in order
  for (size_t i = 0; i < frames->size(); ++i)
    if (!(*frames)[i].held_out) {
      old_train.push_back((*frames)[i].T_W_C);
      new_train.push_back(corrected[i]);
    }
  if (o.loop_deformation == LoopDeformation::kObservers) {
    std::vector<View> views;
    for (const SE3& T : old_train) views.push_back(MakeView(pinhole, T));
    const ObserverDeformation d =
        DeformWithObservers(old_train, new_train, ContributionWeights(map->set, views, o.train.raster), &map->set,
                            o.loop_blend_rounds);
    res.moved = d.moved;
    new_train = d.keyframe_poses;
  } else {
    res.moved = DeformWithKeyframes(old_train, new_train, &map->set);
  }
  MoveFramesWithKeyframes(new_train, frames);
  res.deformed = score();
  RefineAfterLoop(refine_iterations, pinhole, o, frames, map);
  res.refined = score();
  map->frame_T_W_C.clear();
  for (const MapFrame& f : *frames) map->frame_T_W_C.push_back(f.T_W_C);
  res.seconds = SecondsSince(t0);
  return res;
}

}  // namespace dkvins::map

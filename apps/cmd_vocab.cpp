// dkvins vocab: train a bag-of-words vocabulary on binary keyframe descriptors (build), print a
// vocabulary file's header (info), and time loading / transform / database queries (bench).
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "command_registry.h"
#include "core/error.h"
#include "core/sample_stats.h"
#include "core/stop_token.h"
#include "frontend/frontend_options.h"
#include "frontend/tracker.h"
#include "io/euroc_dataset.h"
#include "loop/bow_database.h"
#include "loop/keyframe_describer.h"
#include "loop/vocabulary.h"
#include "loop/vocabulary_io.h"
#include "pipeline/frame_source.h"
#include "pipeline/system_config.h"

namespace dkvins::app {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// CPU time of this thread in ms: unlike wall time, not inflated when the machine is shared.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

struct DescribeArgs {
  std::vector<std::string> datasets;
  std::string config;     // system config YAML: its `frontend` and `loop.describer` describe the images
  std::string frontend = "klt";
  std::string variant;    // learned model variant (ALIKED t16|n16|n32); overrides the config's
  // Set by AddDescribeOptions: whether an option was given explicitly (it then overrides --config).
  const CLI::Option* frontend_opt = nullptr;
  const CLI::Option* variant_opt = nullptr;
  const CLI::Option* corners_opt = nullptr;
  const CLI::Option* features_opt = nullptr;
  int every = 1;
  int max_images = 0;  // 0 = all
  bool both_cameras = false;
  loop::KeyframeDescriberOptions describer;
};

void AddDescribeOptions(CLI::App* c, DescribeArgs* a) {
  c->add_option("--dataset", a->datasets, "EuRoC ASL folder(s) (real or `dkvins sim` output)")->required();
  c->add_option("--config", a->config,
                "System config YAML (e.g. configs/euroc/stereo_imu_aliked.yaml): its frontend section (tracker, "
                "learned.variant, ...) and loop.describer describe the images, as in `dkvins run`; explicit "
                "--frontend/--variant/--corners/--features override it");
  a->frontend_opt = c->add_option("--frontend", a->frontend,
                "klt: ORB (BRIEF) at FAST corners, as the KLT loop detector; orb|sift|akaze|xfeat|aliked|disk: that "
                "front-end's extractor, binarized")
      ->capture_default_str();
  a->variant_opt = c->add_option("--variant", a->variant, "Learned model variant (aliked: t16|n16|n32; default n16)");
  c->add_option("--every", a->every, "Use every N-th frame")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--max-images", a->max_images, "At most M images per dataset (0 = all)")->capture_default_str();
  c->add_flag("--both-cameras", a->both_cameras, "Also describe the right (cam1) images");
  a->corners_opt = c->add_option("--corners", a->describer.extra_fast_corners, "klt: FAST corners per image")->capture_default_str();
  a->features_opt = c->add_option("--features", a->describer.max_extracted_features,
                                  "extractor with loop.reuse_frontend_features off: features per image (on: the "
                                  "front-end's keypoint budget)")
      ->capture_default_str();
}

// Front-end and describer options: defaults, or the config's, then the explicit options.
bool Given(const CLI::Option* o) { return o != nullptr && o->count() > 0; }

void ResolveDescribeOptions(const DescribeArgs& a, frontend::FrontendOptions* fo, loop::KeyframeDescriberOptions* kd) {
  *kd = a.describer;
  if (!a.config.empty()) {
    // LoadFile names the file on a missing file, bad YAML or a bad key / value.
    const pipeline::SystemConfig sc = pipeline::SystemConfig::LoadFile(a.config);
    *fo = sc.frontend;
    *kd = sc.loop.describer;
    if (Given(a.corners_opt)) kd->extra_fast_corners = a.describer.extra_fast_corners;
    if (Given(a.features_opt)) kd->max_extracted_features = a.describer.max_extracted_features;
  }
  if (a.config.empty() || Given(a.frontend_opt)) fo->tracker = a.frontend;
  if (Given(a.variant_opt)) {
    fo->learned.variant = a.variant;
    (void)frontend::ResolvedVariant(fo->tracker, fo->learned.variant);  // ConfigError: no such variant / not learned
  }
  if (const std::string e = fo->Check(); !e.empty()) throw ConfigError("dkvins vocab: frontend: " + e);
  if (const std::string e = kd->Check(); !e.empty()) throw ConfigError("dkvins vocab: describer: " + e);
}

// One DescriptorSet per image of the datasets, in dataset / frame order.
std::vector<loop::DescriptorSet> DescribeDatasets(const DescribeArgs& a, std::string* name) {
  frontend::FrontendOptions fo;
  loop::KeyframeDescriberOptions kd;
  ResolveDescribeOptions(a, &fo, &kd);
  const loop::KeyframeDescriber describer(fo, kd);
  std::cout << fmt::format("describing with frontend.tracker={}{} ({})\n", fo.tracker,
                           fo.learned.variant.empty() ? "" : " learned.variant=" + fo.learned.variant,
                           describer.name());
  *name = describer.name();
  // As `dkvins run` describes keyframes: with loop.reuse_frontend_features (default) an extractor
  // front-end's own extraction of the image (its preprocessing and keypoint budget), else the
  // describer's extraction (--features per image).
  const bool reuse = fo.tracker != "klt" && kd.reuse_frontend_features;
  if (reuse) std::cout << "keypoints: the front-end's extraction (loop.reuse_frontend_features)\n";
  std::vector<loop::DescriptorSet> docs;
  for (const std::string& dir : a.datasets) {
    const io::EurocDataset ds = pipeline::OpenImageDataset(dir);  // EuRoC, TUM-VI or UZH-FPV folder
    std::unique_ptr<frontend::Tracker> trackers[2];
    auto describe = [&](const cv::Mat& img, int cam, Timestamp t) {
      if (!reuse) return describer.Describe(img).descriptors;
      const auto& cams = ds.cameras();
      const int c = cam < static_cast<int>(cams.size()) ? cam : 0;
      if (!trackers[cam]) trackers[cam] = frontend::MakeTracker(fo, cams.at(c), nullptr);
      trackers[cam]->Reset();
      trackers[cam]->Track(t, img, cv::Mat());
      const auto feats = trackers[cam]->LastLeftFeatures();
      return describer.Describe(img, {}, feats.get()).descriptors;
    };
    int used = 0;
    for (std::size_t i = 0; i < ds.frames().size(); i += static_cast<std::size_t>(a.every)) {
      if (a.max_images > 0 && used >= a.max_images) break;
      if (ProcessStopToken().stop_requested()) return docs;  // `vocab build` checks and stops
      cv::Mat left, right;
      if (!ds.LoadImages(ds.frames()[i], &left, a.both_cameras ? &right : nullptr)) continue;
      docs.push_back(describe(left, 0, ds.frames()[i].t));
      if (a.both_cameras && !right.empty()) docs.push_back(describe(right, 1, ds.frames()[i].t));
      ++used;
    }
    std::cout << fmt::format("{}: {} frames used\n", dir, used);
  }
  return docs;
}

struct BuildArgs {
  DescribeArgs d;
  loop::VocabularyOptions v;
  std::string out;
};

// SIGINT / SIGTERM during a build: the describing stops at the next image (the training step,
// once started, runs to its end), nothing is written (SaveVocabulary goes through NAME.tmp +
// rename, so a second signal cannot leave a half file either) and the exit status is 128 + signal.
int Interrupted(const std::string& out) {
  const int sig = ProcessStopToken().signal();
  std::cerr << "dkvins vocab build: interrupted by " << SignalName(sig) << "; no vocabulary written to " << out << "\n";
  return ExitStatusForSignal(sig);
}

int RunBuild(const BuildArgs& a) {
  InstallStopSignalHandlers();
  const auto t0 = Clock::now();
  std::string name;
  const std::vector<loop::DescriptorSet> docs = DescribeDatasets(a.d, &name);
  if (ProcessStopToken().stop_requested()) return Interrupted(a.out);
  const auto t1 = Clock::now();
  loop::VocabularyOptions vo = a.v;
  vo.descriptor_name = name;
  const loop::Vocabulary voc = loop::Vocabulary::Train(docs, vo);
  if (ProcessStopToken().stop_requested()) return Interrupted(a.out);
  const auto t2 = Clock::now();
  std::filesystem::path out(a.out);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  loop::SaveVocabulary(voc, a.out);
  const auto t3 = Clock::now();
  std::cout << fmt::format(
      "vocabulary {}: k={} L={} words={} nodes={} bits={} descriptor={} from {} images / {} descriptors\n"
      "times: describe {:.2f} s, train {:.2f} s, save {:.3f} s; tree memory {:.1f} MiB, peak RSS {:.1f} MiB, file "
      "{:.2f} MiB\n",
      a.out, voc.k(), voc.levels(), voc.size(), voc.num_nodes(), voc.descriptor_bits(), name,
      voc.data().training_images, voc.data().training_descriptors, Seconds(t0, t1), Seconds(t1, t2), Seconds(t2, t3),
      voc.MemoryBytes() / 1048576.0, PeakRssMiB(), std::filesystem::file_size(a.out) / 1048576.0);
  if (const int sig = ProcessStopToken().signal()) return ExitStatusForSignal(sig);  // signalled once complete
  return 0;
}

int RunInfo(const std::string& file) {
  const auto t0 = Clock::now();
  const loop::Vocabulary voc = loop::LoadVocabulary(file);
  const auto t1 = Clock::now();
  std::size_t max_depth = 0;
  for (const auto& n : voc.data().nodes) max_depth = std::max<std::size_t>(max_depth, n.depth);
  std::cout << fmt::format(
      "file:                 {} ({} bytes, format version {})\n"
      "branching factor k:   {}\ndepth L:              {} (deepest leaf {})\nwords:                {}\n"
      "nodes:                {}\ndescriptor bits:      {}\ndescriptor:           {}\n"
      "training images:      {}\ntraining descriptors: {}\nload time:            {:.1f} ms\n",
      file, std::filesystem::file_size(file), loop::kVocabularyFileVersion, voc.k(), voc.levels(), max_depth, voc.size(),
      voc.num_nodes(), voc.descriptor_bits(), voc.data().descriptor_name.empty() ? "?" : voc.data().descriptor_name,
      voc.data().training_images, voc.data().training_descriptors, 1e3 * Seconds(t0, t1));
  return 0;
}

struct BenchArgs {
  DescribeArgs d;
  std::string vocab;
  int entries = 1000;
  int queries = 200;
  int repeats = 5;
};

// Load time (median of `repeats`), transform time per image, and query time with `entries`
// database entries: the images of the datasets are added in order (cycled when there are fewer
// images than entries, with fresh ids), then `queries` of them are queried.
int RunBench(const BenchArgs& a) {
  std::vector<double> load_ms, load_cpu_ms;
  loop::Vocabulary voc;
  for (int r = 0; r < a.repeats; ++r) {
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    voc = loop::LoadVocabulary(a.vocab);
    load_cpu_ms.push_back(ThreadCpuMs() - c0);
    load_ms.push_back(1e3 * Seconds(t0, Clock::now()));
  }
  std::string name;
  const std::vector<loop::DescriptorSet> docs = DescribeDatasets(a.d, &name);
  if (docs.empty()) throw DataError("dkvins vocab bench: no images");
  std::vector<loop::BowVector> bows(docs.size());
  std::vector<loop::FeatureVector> fvs(docs.size());
  std::vector<double> transform_ms;
  std::size_t total_words = 0, total_descriptors = 0;
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const auto t0 = Clock::now();
    voc.Transform(docs[i], &bows[i], &fvs[i], 2);
    transform_ms.push_back(1e3 * Seconds(t0, Clock::now()));
    total_words += bows[i].size();
    total_descriptors += docs[i].size();
  }
  loop::BowDatabase db;
  const auto ta = Clock::now();
  for (int e = 0; e < a.entries; ++e) db.Add(e, bows[static_cast<std::size_t>(e) % bows.size()], fvs[static_cast<std::size_t>(e) % fvs.size()]);
  const double add_ms = 1e3 * Seconds(ta, Clock::now());
  std::vector<double> query_ms, query_cpu_ms;
  std::size_t results = 0;
  for (int q = 0; q < a.queries; ++q) {
    const auto& bow = bows[static_cast<std::size_t>(q * 7919) % bows.size()];
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    const auto res = db.Query(bow, 10, a.entries - 50, 0.0);
    query_cpu_ms.push_back(ThreadCpuMs() - c0);
    query_ms.push_back(1e3 * Seconds(t0, Clock::now()));
    results += res.size();
  }
  std::cout << fmt::format(
      "vocabulary {}: {} words, k={} L={}, {} bits\n"
      "load: median {:.2f} ms wall, {:.2f} ms CPU over {} loads\n"
      "transform: {} images, {:.0f} descriptors and {:.0f} words per image, median {:.3f} ms\n"
      "database: {} entries added in {:.1f} ms; query (top 10, last 50 excluded): median {:.3f} ms, p95 {:.3f} ms, "
      "max {:.3f} ms wall; CPU median {:.3f} ms, p95 {:.3f} ms, over {} queries\npeak RSS {:.1f} MiB\n",
      a.vocab, voc.size(), voc.k(), voc.levels(), voc.descriptor_bits(), Median(load_ms), Median(load_cpu_ms), load_ms.size(), docs.size(),
      static_cast<double>(total_descriptors) / docs.size(),
      static_cast<double>(total_words) / docs.size(), Median(transform_ms), db.Size(), add_ms, Median(query_ms),
      Percentile(query_ms, 0.95), *std::max_element(query_ms.begin(), query_ms.end()), Median(query_cpu_ms), Percentile(query_cpu_ms, 0.95),
      query_ms.size(), PeakRssMiB());
  (void)results;
  return 0;
}

CommandRegistrar reg("vocab", [](CLI::App& app) -> std::function<int()> {
  CLI::App* c = app.add_subcommand("vocab", "Bag-of-words vocabulary for loop closure: build, info, bench");
  c->require_subcommand(1);

  auto b = std::make_shared<BuildArgs>();
  CLI::App* cb = c->add_subcommand("build", "Train a vocabulary on keyframe descriptors of datasets");
  AddDescribeOptions(cb, &b->d);
  cb->add_option("--k", b->v.k, "Branching factor")->capture_default_str();
  cb->add_option("--levels", b->v.levels, "Depth L")->capture_default_str();
  cb->add_option("--iterations", b->v.max_iterations, "k-majority iterations per node")->capture_default_str();
  cb->add_option("--seed", b->v.seed, "Seed of the k-medians++ seeding")->capture_default_str();
  cb->add_option("--threads", b->v.threads, "Assignment threads (same result for any count)")->capture_default_str();
  cb->add_option("--out", b->out, "Output vocabulary file")->required();

  auto info_file = std::make_shared<std::string>();
  CLI::App* ci = c->add_subcommand("info", "Print a vocabulary file's parameters");
  ci->add_option("--vocab,file", *info_file, "Vocabulary file (--vocab FILE or FILE, as for vocab bench)")->required();

  auto bench = std::make_shared<BenchArgs>();
  CLI::App* cq = c->add_subcommand("bench", "Time vocabulary loading, transform and database queries");
  AddDescribeOptions(cq, &bench->d);
  cq->add_option("--vocab,file", bench->vocab, "Vocabulary file (--vocab FILE or FILE, as for vocab info)")->required();
  cq->add_option("--entries", bench->entries, "Database entries")->capture_default_str()->check(CLI::Range(51, 10000000));
  cq->add_option("--queries", bench->queries, "Queries")->capture_default_str()->check(CLI::PositiveNumber);
  cq->add_option("--repeats", bench->repeats, "Vocabulary loads")->capture_default_str()->check(CLI::PositiveNumber);

  return [cb, ci, cq, b, info_file, bench]() -> int {
    if (cb->parsed()) {
      if (const std::string e = b->v.Check(); !e.empty()) throw ConfigError("dkvins vocab build: " + e);
      return RunBuild(*b);
    }
    if (ci->parsed()) return RunInfo(*info_file);
    if (cq->parsed()) return RunBench(*bench);
    return 1;
  };
});

}  // namespace
}  // namespace dkvins::app

// dkvins bag: look into a ROS bag (ROS 1, or rosbag2 with sqlite3 storage) without ROS.
//   bag info FILE    topics, types, message counts, rates, duration, chunks (from the index only)
//   bag check FILE   reads every frame as `dkvins run` would (same --topics / --calib): frames,
//                    stereo pairs, IMU samples, damaged messages, time and peak memory
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>

#include <fmt/format.h>

#include "command_registry.h"
#include "core/error.h"
#include "core/sample_stats.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag2/sqlite_bag.h"
#include "pipeline/bag_frame_source.h"
#include "pipeline/stage_stats.h"

namespace dkvins::app {
namespace {

// rosbag2 (sqlite3): what its database says (no chunks).
int RunInfo2(const std::string& path) {
  const auto bag = io::Rosbag2Reader::Open(path);
  const auto& index = bag->index();
  std::cout << fmt::format("path:      {}\nformat:    rosbag2 (sqlite3: {})\nsize:      {:.1f} MiB\n", path,
                           bag->database(), static_cast<double>(bag->file_size()) / (1 << 20));
  if (!index.empty()) {
    const Timestamp t0 = index.front().time, t1 = index.back().time;
    std::cout << fmt::format("duration:  {:.3f} s\nstart:     {:.6f} s\nend:       {:.6f} s\n", ToSeconds(t1 - t0),
                             ToSeconds(t0), ToSeconds(t1));
  }
  std::cout << fmt::format("messages:  {}\ntopics:\n", index.size());
  for (const auto& t : bag->Topics())
    std::cout << fmt::format("  {:<28} {:>8} msgs  {:>8.2f} Hz  {}\n", t.topic, t.count, t.RateHz(), t.type);
  return kExitOk;
}

int RunInfo(const std::string& path) {
  if (io::IsRosbag2Path(path)) return RunInfo2(path);
  if (!std::filesystem::is_regular_file(path)) throw DataError(path + ": bag file not found");
  const auto bag = io::BagReader::Open(path);
  const auto& index = bag->index();
  std::map<std::string, int> compression;
  for (const auto& c : bag->chunks()) ++compression[c.compression];
  std::string chunks;
  for (const auto& [name, n] : compression) chunks += fmt::format("{}{} {}", chunks.empty() ? "" : ", ", n, name);
  std::cout << fmt::format("path:      {}\nversion:   2.0\nsize:      {:.1f} MiB\n", path,
                           static_cast<double>(bag->file_size()) / (1 << 20));
  if (!index.empty()) {
    const Timestamp t0 = index.front().time, t1 = index.back().time;
    std::cout << fmt::format("duration:  {:.3f} s\nstart:     {:.6f} s\nend:       {:.6f} s\n", ToSeconds(t1 - t0),
                             ToSeconds(t0), ToSeconds(t1));
  }
  std::cout << fmt::format("messages:  {}\nchunks:    {} ({})\ntopics:\n", index.size(), bag->chunks().size(),
                           chunks.empty() ? "none" : chunks);
  for (const auto& t : bag->Topics())
    std::cout << fmt::format("  {:<28} {:>8} msgs  {:>8.2f} Hz  {}\n", t.topic, t.count, t.RateHz(), t.type);
  return kExitOk;
}

int RunCheck(const std::string& path, const pipeline::BagSourceOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  pipeline::BagFrameSource source(path, options);
  pipeline::FrameInput f;
  long frames = 0, stereo = 0, skipped = 0, imu = 0;
  Timestamp first = 0, last = 0;
  while (source.Next(&f)) {
    if (frames == 0) first = f.t;
    last = f.t;
    ++frames;
    stereo += !f.right.empty();
    skipped += f.skip;
    imu += static_cast<long>(f.imu.size());
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << fmt::format("{}: {} frames ({} stereo, {} skipped) over {:.3f} s, {} IMU samples handed out "
                           "(windows overlap by a sample)\n",
                           path, frames, stereo, skipped, ToSeconds(last - first), imu);
  std::cout << fmt::format("  calibration: {}\n  read in {:.2f} s ({:.1f} MiB/s), {} chunk decompressions, peak memory "
                           "{:.1f} MiB\n",
                           source.calibration_source(), secs,
                           static_cast<double>(source.reader().file_size()) / (1 << 20) / std::max(secs, 1e-9),
                           source.reader().chunks_decompressed(), PeakRssMiB());
  return frames > 0 ? kExitOk : kExitRunFailed;
}

CommandRegistrar reg("bag", [](CLI::App& app) -> std::function<int()> {
  CLI::App* c = app.add_subcommand("bag", "Inspect a ROS bag (format 2.0) without ROS: info, check");
  c->require_subcommand(1);
  auto file = std::make_shared<std::string>();
  CLI::App* ci = c->add_subcommand("info", "Topics, types, message counts, rates, duration and chunks of a bag");
  ci->add_option("file", *file, "the .bag file")->required();
  auto options = std::make_shared<pipeline::BagSourceOptions>();
  auto topics = std::make_shared<std::vector<std::string>>();
  CLI::App* cc = c->add_subcommand("check", "Read every frame as `dkvins run` would; counts, time, peak memory");
  cc->add_option("file", *file, "the .bag file")->required();
  cc->add_option("--topics", *topics, "image topic(s) cam0[,cam1] and IMU topic (default EuRoC's)")->delimiter(',');
  cc->add_option("--calib", options->calib,
                 "Kalibr camchain.yaml or a folder with cam0/sensor.yaml ... (default: EuRoC's for an EuRoC bag)");
  cc->add_option("--imu", options->imu_calib, "Kalibr imu.yaml (with --calib camchain.yaml)");
  return [ci, cc, file, options, topics]() -> int {
    if (ci->parsed()) return RunInfo(*file);
    if (!topics->empty()) options->topics = *topics;
    if (cc->parsed()) return RunCheck(*file, *options);
    return kExitBadInput;
  };
});

}  // namespace
}  // namespace dkvins::app

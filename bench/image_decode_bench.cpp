// Micro-benchmark of reading one camera image: dkvins::io::DecodePngGrey (libdeflate + own row
// unfiltering) against cv::imdecode, on a real EuRoC PNG from ../shared (issue 14: image loading
// was a fifth of a run's CPU time). The file is read once; only the decoding is timed.
// Usage: build/dkvins_bench_image_decode [PNG]   (default: the first image of the micro slice)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "io/png_grey.h"

namespace {

std::vector<uint8_t>& PngBytes() {
  static std::vector<uint8_t> bytes;
  return bytes;
}

void BM_DecodePngGrey(benchmark::State& state) {
  const std::vector<uint8_t>& png = PngBytes();
  cv::Mat image;
  std::string error;
  for (auto _ : state) {
    if (dkvins::io::DecodePngGrey(png.data(), png.size(), &image, &error) != dkvins::io::PngGreyStatus::kDecoded) {
      state.SkipWithError(("DecodePngGrey: " + error).c_str());
      break;
    }
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_DecodePngGrey)->Unit(benchmark::kMillisecond);

void BM_OpenCvImdecode(benchmark::State& state) {
  const std::vector<uint8_t>& png = PngBytes();
  for (auto _ : state) {
    cv::Mat image = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_OpenCvImdecode)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::string path = DKVINS_SOURCE_DIR "/../shared/data/euroc_v101_micro/mav0/cam0/data/1403715273262142976.png";
  if (argc > 1) path = argv[1];
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::printf("SKIPPED: %s is absent (pass a PNG as the argument)\n", path.c_str());
    return 0;
  }
  PngBytes().assign(std::istreambuf_iterator<char>(in), {});
  std::printf("image: %s (%zu bytes)\n", path.c_str(), PngBytes().size());
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}

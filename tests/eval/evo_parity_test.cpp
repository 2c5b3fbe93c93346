// Parity with evo (v1.36.5 semantics) on the reference inputs of ../shared/data/eval_reference.
//
// evo is not installed here, so the expected values come from tools/evo_reference.py, an
// independent numpy implementation of evo's documented pipeline (nearest-time association
// within --t_max_diff 0.01 s iterating the shorter trajectory, Umeyama alignment of the
// estimate onto the reference, APE/RPE translation part, numpy statistics). Each case names
// the exact command, run from the repository root, that printed its numbers; the equivalent
// evo call is `evo_ape/evo_rpe {tum|euroc} GT EST -a [--correct_scale] [--delta D --delta_unit U]`.
// The C++ must agree to 1e-6 relative (the readers here parse stamps exactly in ns; the
// reference uses float seconds as evo does, so this also checks that this does not change
// any association).
#include <cmath>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "support/test_paths.h"

namespace dkvins::eval {
namespace {

struct ParityCase {
  const char* name;
  const char* est;  // relative to ../shared/data
  const char* gt;
  Alignment alignment;
  double rpe_delta;
  RpeUnit rpe_unit;
  int matched;
  double scale;
  ErrorStats ape;  // rmse, mean, median, std, min, max, sse, count
  ErrorStats rpe;
};

void PrintTo(const ParityCase& c, std::ostream* os) { *os << c.name; }

// clang-format off
const ParityCase kCases[] = {
    // V102_se3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/V102.txt ../shared/data/eval_reference/V102_groundtruth.csv --align se3 --delta 1 --delta-unit f
    {"V102_se3", "eval_reference/V102.txt", "eval_reference/V102_groundtruth.csv", Alignment::kSE3, 1, RpeUnit::kFrames, 798, 1.0,
     {0.09172711520685738, 0.08152162194619839, 0.07791194901949508, 0.04204864824739545, 0.002619987097383053, 0.2558167338139706, 6.714263204009324, 798},
     {0.015076710159641328, 0.006106922465380443, 0.004183939336058578, 0.01378450895896055, 0.00011469502653280422, 0.21740892442745754, 0.18116382982255214, 797}},
    // V102_sim3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/V102.txt ../shared/data/eval_reference/V102_groundtruth.csv --align sim3 --delta 1 --delta-unit f
    {"V102_sim3", "eval_reference/V102.txt", "eval_reference/V102_groundtruth.csv", Alignment::kSim3, 1, RpeUnit::kFrames, 798, 0.9796982521745788,
     {0.08384138804295285, 0.0748410847826337, 0.07194517866622588, 0.03779140613324189, 0.0070002905794238944, 0.2266517923827696, 5.60944392247726, 798},
     {0.014710654642480824, 0.00602270151796708, 0.004358350918413591, 0.013421267691087145, 0.0001091601900846395, 0.21302909138231954, 0.17247347792824308, 797}},
    // V102_none: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/V102.txt ../shared/data/eval_reference/V102_groundtruth.csv --align none --delta 1 --delta-unit f
    {"V102_none", "eval_reference/V102.txt", "eval_reference/V102_groundtruth.csv", Alignment::kNone, 1, RpeUnit::kFrames, 798, 1.0,
     {2.5541740462181335, 2.5072878884642713, 2.377860678157887, 0.4871473111233262, 1.7521054261676152, 3.6551520318116726, 5205.9964365827, 798},
     {0.015076710159641337, 0.006106922465380461, 0.004183939336058204, 0.013784508958960549, 0.00011469502653265187, 0.21740892442745766, 0.18116382982255233, 797}},
    // V102_se3_rpe1m: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/V102.txt ../shared/data/eval_reference/V102_groundtruth.csv --align se3 --delta 1 --delta-unit m
    {"V102_se3_rpe1m", "eval_reference/V102.txt", "eval_reference/V102_groundtruth.csv", Alignment::kSE3, 1, RpeUnit::kMeters, 798, 1.0,
     {0.09172711520685738, 0.08152162194619839, 0.07791194901949508, 0.04204864824739545, 0.002619987097383053, 0.2558167338139706, 6.714263204009324, 798},
     {0.05323434230745964, 0.0446306878820167, 0.035761194430146366, 0.029017182841995434, 0.009379413105332333, 0.140637437061788, 0.20120655926445286, 71}},
    // MH01_stereo_se3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_stereo_MH_01.txt ../shared/data/euroc_groundtruth/MH_01_easy.txt --align se3 --delta 1 --delta-unit f
    {"MH01_stereo_se3", "eval_reference/laptop_vio_stereo_MH_01.txt", "euroc_groundtruth/MH_01_easy.txt", Alignment::kSE3, 1, RpeUnit::kFrames, 3638, 1.0,
     {0.08133617055333987, 0.07655625961411602, 0.07889694392644056, 0.027472017657574024, 0.015744176911918026, 0.1887448592855367, 24.06745326534589, 3638},
     {0.00365719270898398, 0.002396130785010789, 0.0016346673193186458, 0.0027628998844998285, 4.602451733038726e-06, 0.04551089990572981, 0.04864508780321799, 3637}},
    // MH01_stereo_sim3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_stereo_MH_01.txt ../shared/data/euroc_groundtruth/MH_01_easy.txt --align sim3 --delta 1 --delta-unit f
    {"MH01_stereo_sim3", "eval_reference/laptop_vio_stereo_MH_01.txt", "euroc_groundtruth/MH_01_easy.txt", Alignment::kSim3, 1, RpeUnit::kFrames, 3638, 1.0049621572746825,
     {0.07850701073458842, 0.07229108895559218, 0.0674275380532382, 0.03061615900297488, 0.0047512334356429676, 0.19922406048542585, 22.42226997204108, 3638},
     {0.0036768710848452636, 0.002411377513548637, 0.0016306405118151838, 0.002775723232190699, 4.712385363130649e-06, 0.045653730757763876, 0.0491699886045154, 3637}},
    // MH01_stereo_sim3_rpe2m: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_stereo_MH_01.txt ../shared/data/euroc_groundtruth/MH_01_easy.txt --align sim3 --delta 2 --delta-unit m
    {"MH01_stereo_sim3_rpe2m", "eval_reference/laptop_vio_stereo_MH_01.txt", "euroc_groundtruth/MH_01_easy.txt", Alignment::kSim3, 2, RpeUnit::kMeters, 3638, 1.0049621572746825,
     {0.07850701073458842, 0.07229108895559218, 0.0674275380532382, 0.03061615900297488, 0.0047512334356429676, 0.19922406048542585, 22.42226997204108, 3638},
     {0.049195163922770374, 0.04260433422843035, 0.03864937383574474, 0.024597456338825905, 0.005797301279681486, 0.12365244740428637, 0.09438640198214167, 39}},
    // V202_stereo_se3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_stereo_V2_02.txt ../shared/data/euroc_groundtruth/V2_02_medium.txt --align se3 --delta 1 --delta-unit f
    {"V202_stereo_se3", "eval_reference/laptop_vio_stereo_V2_02.txt", "euroc_groundtruth/V2_02_medium.txt", Alignment::kSE3, 1, RpeUnit::kFrames, 2269, 1.0,
     {0.131907057791276, 0.12015802137759699, 0.10360526373053333, 0.05441986580075311, 0.042608060570167285, 0.3690462630195102, 39.47940173009769, 2269},
     {0.0058445090502939195, 0.00350594874566025, 0.002473200178475011, 0.004676174657962516, 7.928943329039626e-05, 0.1474767661157062, 0.07747099273637836, 2268}},
    // V202_stereo_sim3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_stereo_V2_02.txt ../shared/data/euroc_groundtruth/V2_02_medium.txt --align sim3 --delta 1 --delta-unit f
    {"V202_stereo_sim3", "eval_reference/laptop_vio_stereo_V2_02.txt", "euroc_groundtruth/V2_02_medium.txt", Alignment::kSim3, 1, RpeUnit::kFrames, 2269, 0.9865253406929222,
     {0.12867550529946764, 0.11631503196151015, 0.09725999866068961, 0.05502907416871736, 0.036924818676457506, 0.3467189681281512, 37.568708071782375, 2269},
     {0.00578083099789669, 0.0035062579127897826, 0.002515268280120167, 0.0045961029661270945, 7.896501279224135e-05, 0.14543204433073803, 0.07579203993551965, 2268}},
    // MH05_mono_se3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_mono_MH_05.txt ../shared/data/euroc_groundtruth/MH_05_difficult.txt --align se3 --delta 1 --delta-unit f
    {"MH05_mono_se3", "eval_reference/laptop_vio_mono_MH_05.txt", "euroc_groundtruth/MH_05_difficult.txt", Alignment::kSE3, 1, RpeUnit::kFrames, 2216, 1.0,
     {0.20727493911643444, 0.19830001000131997, 0.20790286607109534, 0.060332465714555486, 0.06698451252367105, 0.34698585574259655, 95.20578725475906, 2216},
     {0.0076866496116424765, 0.005435364889737384, 0.003957804365148296, 0.005435199238995159, 1.6217706098459905e-05, 0.06233497496209005, 0.13087234968854203, 2215}},
    // MH05_mono_sim3: /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_mono_MH_05.txt ../shared/data/euroc_groundtruth/MH_05_difficult.txt --align sim3 --delta 1 --delta-unit f
    {"MH05_mono_sim3", "eval_reference/laptop_vio_mono_MH_05.txt", "euroc_groundtruth/MH_05_difficult.txt", Alignment::kSim3, 1, RpeUnit::kFrames, 2216, 0.9853454803843705,
     {0.1802465792447076, 0.16486972721939114, 0.17176264560002338, 0.07284780282220064, 0.014578014526902413, 0.39424137238703394, 71.99524579399176, 2216},
     {0.007535270915118885, 0.0052944566977302255, 0.003832844343612826, 0.005361812756903787, 1.6417637193854242e-05, 0.06212581858927612, 0.1257683816977841, 2215}},
};
// clang-format on

void ExpectStatsNear(const ErrorStats& got, const ErrorStats& want, const std::string& what) {
  auto rel = [](double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); };
  EXPECT_EQ(got.count, want.count) << what;
  EXPECT_LT(rel(got.rmse, want.rmse), 1e-6) << what << " rmse " << got.rmse << " vs " << want.rmse;
  EXPECT_LT(rel(got.mean, want.mean), 1e-6) << what << " mean " << got.mean << " vs " << want.mean;
  EXPECT_LT(rel(got.median, want.median), 1e-6) << what << " median " << got.median << " vs " << want.median;
  EXPECT_LT(rel(got.std, want.std), 1e-6) << what << " std " << got.std << " vs " << want.std;
  EXPECT_LT(rel(got.min, want.min), 1e-6) << what << " min " << got.min << " vs " << want.min;
  EXPECT_LT(rel(got.max, want.max), 1e-6) << what << " max " << got.max << " vs " << want.max;
  EXPECT_LT(rel(got.sse, want.sse), 1e-6) << what << " sse " << got.sse << " vs " << want.sse;
}

class EvoParity : public ::testing::TestWithParam<ParityCase> {};

TEST_P(EvoParity, MatchesReferenceImplementation) {
  DKVINS_REQUIRE_SHARED("data/eval_reference");
  DKVINS_REQUIRE_SHARED("data/euroc_groundtruth");
  const ParityCase& c = GetParam();
  const auto data = test::SharedDir() / "data";
  Diagnostics diag;
  const Trajectory est = io::ReadTrajectoryAuto((data / c.est).string(), &diag);
  const Trajectory gt = io::ReadTrajectoryAuto((data / c.gt).string(), &diag);
  EvalOptions opt;
  opt.alignment = c.alignment;
  opt.rpe_delta = c.rpe_delta;
  opt.rpe_unit = c.rpe_unit;
  const EvalResult r = Evaluate(est, gt, opt);
  EXPECT_EQ(r.ate.matched.association.size(), c.matched);
  EXPECT_NEAR(r.ate.matched.alignment.scale, c.scale, 1e-6 * c.scale);
  ExpectStatsNear(r.ate.stats, c.ape, std::string(c.name) + " APE");
  ExpectStatsNear(r.rpe.stats, c.rpe, std::string(c.name) + " RPE");
}

INSTANTIATE_TEST_SUITE_P(EvalReference, EvoParity, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<ParityCase>& i) { return std::string(i.param.name); });

// Data quirks from the README: V102.txt has 4 duplicated stamps (all kept, as evo does) and
// 9 trailing poses past the end of the ground truth (dropped by the 0.01 s limit).
TEST(EvoParityData, V102QuirksAreHandledLikeEvo) {
  DKVINS_REQUIRE_SHARED("data/eval_reference");
  const auto dir = test::SharedDir() / "data" / "eval_reference";
  const Trajectory est = io::ReadTrajectoryAuto((dir / "V102.txt").string());
  const Trajectory gt = io::ReadTrajectoryAuto((dir / "V102_groundtruth.csv").string());
  const Association a = Associate(est, gt, 0.01);
  EXPECT_EQ(a.size(), 807 - 9);
  int beyond = 0;
  for (const auto& p : est) beyond += p.t > gt.back().t + 10000000;
  EXPECT_EQ(beyond, 9);
  int shared_partner = 0;
  for (int k = 1; k < a.size(); ++k) shared_partner += a.gt_index[k] == a.gt_index[k - 1];
  EXPECT_EQ(shared_partner, 4);
}

}  // namespace
}  // namespace dkvins::eval

#include "eval/eval_json.h"

namespace dkvins::eval {

nlohmann::json ToJson(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"sse", s.sse},       {"count", s.count}};
}

nlohmann::json ToJson(const AlignResult& a) {
  const Quat& q = a.T.so3();
  const Vec3& t = a.T.t();
  return {{"scale", a.scale},
          {"translation", {t.x(), t.y(), t.z()}},
          {"rotation_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

nlohmann::json ToJson(const EvalResult& r) {
  nlohmann::json j;
  j["options"] = {{"alignment", ToString(r.options.alignment)},
                  {"max_diff_s", r.options.max_diff_s},
                  {"rpe_delta", r.options.rpe_delta},
                  {"rpe_unit", ToString(r.options.rpe_unit)}};
  j["num_est"] = r.num_est;
  j["num_gt"] = r.num_gt;
  j["matched"] = r.ate.matched.association.size();
  j["alignment"] = ToJson(r.ate.matched.alignment);
  j["ate"] = ToJson(r.ate.stats);
  j["rpe"] = ToJson(r.rpe.stats);
  j["ate_rot_deg"] = ToJson(r.ate.rot_stats);
  j["rpe_rot_deg"] = ToJson(r.rpe.rot_stats);
  return j;
}

}  // namespace dkvins::eval

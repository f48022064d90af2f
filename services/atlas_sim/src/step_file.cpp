#include "foothold/atlas_sim/step_file.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

#include "foothold/common/geometry.hpp"
#include "foothold/common/validate.hpp"

namespace foothold::atlas_sim {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& problem) {
  throw InvalidInput(source + ": field '" + field + "': " + problem);
}

Eigen::Vector3d read_vector3(const json& step, const char* key, const std::string& source,
                             const std::string& where) {
  const std::string field = where + "." + key;
  if (!step.contains(key)) fail(source, field, "is missing");
  const json& v = step.at(key);
  if (!v.is_array() || v.size() != 3) fail(source, field, "expected a list of 3 numbers");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    const std::string element = field + "[" + std::to_string(i) + "]";
    if (!v[i].is_number()) fail(source, element, "expected a number");
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) fail(source, element, "is not finite");
  }
  return out;
}

}  // namespace

std::vector<StepTarget> parse_steps_json(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InvalidInput(source + ": not JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("steps") || !doc.at("steps").is_array()) {
    fail(source, "steps", "expected a list of steps");
  }
  std::vector<StepTarget> steps;
  for (std::size_t k = 0; k < doc.at("steps").size(); ++k) {
    const json& s = doc.at("steps")[k];
    const std::string where = "steps[" + std::to_string(k) + "]";
    if (!s.is_object()) fail(source, where, "expected an object");
    const std::string foot =
        s.contains("foot") && s.at("foot").is_string() ? s.at("foot").get<std::string>() : "";
    if (foot != "left" && foot != "right") fail(source, where + ".foot", "expected \"left\" or \"right\"");
    StepTarget t;
    t.index = static_cast<int>(k);
    t.foot = foot == "left" ? Foot::kLeft : Foot::kRight;
    const Eigen::Vector3d p = read_vector3(s, "position", source, where);
    const Eigen::Vector3d rpy = read_vector3(s, "rpy", source, where);
    t.X_WF = make_isometry(p.x(), p.y(), p.z(), rpy.x(), rpy.y(), rpy.z());
    steps.push_back(t);
  }
  return steps;
}

WalkResult walk(const terrain::World& world, const SimOptions& options,
                const std::vector<StepTarget>& steps) {
  SteppingSim sim(world, options);
  std::string why;
  if (!sim.submit(1, steps, &why)) throw InvalidInput("the controller refuses the steps: " + why);
  WalkResult result;
  constexpr double kDt_s = 0.01;
  // Generous: every step at its own timing, plus a margin.
  double limit_s = 1.0;
  for (const StepTarget& s : steps) {
    limit_s += (s.swing_s > 0 ? s.swing_s : options.default_swing_s) +
               (s.transfer_s > 0 ? s.transfer_s : options.default_transfer_s);
  }
  while (sim.time_s() < limit_s) {
    sim.step(kDt_s);
    for (const StepEvent& e : sim.take_events()) {
      if (e.type == StepEvent::Type::kTouchdown) {
        StepTarget landed = steps[static_cast<std::size_t>(e.step_index - steps.front().index)];
        landed.X_WF = sim.true_foot(landed.foot);
        result.landed.push_back(landed);
        result.duration_s = e.time_s;
      }
      if (e.type == StepEvent::Type::kFall) result.duration_s = e.time_s;
    }
    if (sim.behavior().behavior == Behavior::kFallen || sim.feedback().n_queued == 0) break;
  }
  result.completed_steps = static_cast<int>(result.landed.size());
  result.behavior = sim.behavior();
  return result;
}

std::string walk_result_json(const WalkResult& result, const std::string& course_name) {
  json out;
  out["course"] = course_name;
  out["completed_steps"] = result.completed_steps;
  out["fell"] = result.behavior.fall_count > 0;
  out["fall_code"] = static_cast<int>(result.behavior.fall_reason);
  out["fall_reason"] = result.behavior.fall_detail;
  out["duration_s"] = result.duration_s;
  out["landed"] = json::array();
  for (const StepTarget& s : result.landed) {
    const Eigen::Vector3d p = s.X_WF.translation();
    const Eigen::Vector3d rpy = rpy_from_rotation(s.X_WF.rotation());
    out["landed"].push_back({{"index", s.index},
                             {"foot", foot_name(s.foot)},
                             {"position", {p.x(), p.y(), p.z()}},
                             {"rpy", {rpy.x(), rpy.y(), rpy.z()}}});
  }
  return out.dump(2) + "\n";
}

}  // namespace foothold::atlas_sim

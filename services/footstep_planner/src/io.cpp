#include "foothold/footstep_planner/io.hpp"

#include "foothold/common/validate.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace foothold::footstep_planner {
namespace {

using nlohmann::json;

constexpr size_t kMaxRegions = 100000;
constexpr size_t kMaxVertices = 10000;
constexpr double kMaxCoordinate_m = 1e5;

[[noreturn]] void fail(const std::string& file, const std::string& field, const std::string& problem) {
  throw InvalidInput(file + ": " + field + ": " + problem);
}

json load(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "(file)", "cannot open");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    fail(path, "(file)", std::string("not valid JSON: ") + e.what());
  }
}

const json& member(const std::string& file, const json& obj, const std::string& field, const std::string& key) {
  if (!obj.is_object()) fail(file, field, "expected an object");
  auto it = obj.find(key);
  if (it == obj.end()) fail(file, field + "." + key, "missing");
  return *it;
}

double number(const std::string& file, const json& v, const std::string& field) {
  if (!v.is_number()) fail(file, field, "expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(file, field, "not finite");
  if (std::abs(x) > kMaxCoordinate_m) fail(file, field, "absurdly large");
  return x;
}

std::vector<double> numbers(const std::string& file, const json& v, const std::string& field, size_t count) {
  if (!v.is_array() || v.size() != count) fail(file, field, "expected an array of " + std::to_string(count) + " numbers");
  std::vector<double> out;
  for (size_t i = 0; i < count; ++i) out.push_back(number(file, v[i], field + "[" + std::to_string(i) + "]"));
  return out;
}

std::vector<Eigen::Vector3d> polygon(const std::string& file, const json& v, const std::string& field) {
  if (!v.is_array()) fail(file, field, "expected an array of [x,y,z] vertices");
  if (v.size() > kMaxVertices) fail(file, field, "too many vertices");
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < v.size(); ++i) {
    const auto p = numbers(file, v[i], field + "[" + std::to_string(i) + "]", 3);
    out.emplace_back(p[0], p[1], p[2]);
  }
  return out;
}

FootPose side_foot(const Eigen::Vector3d& mid, double yaw, double offset) {
  FootPose f;
  f.p_W = mid + Eigen::Vector3d(-std::sin(yaw) * offset, std::cos(yaw) * offset, 0.0);
  f.yaw_rad = yaw;
  return f;
}

}  // namespace

RegionsFile read_regions(const std::string& path, double nominal_width_m) {
  const json doc = load(path);
  RegionsFile out;
  const json& regions = member(path, doc, "(root)", "regions");
  if (!regions.is_array()) fail(path, "regions", "expected an array");
  if (regions.size() > kMaxRegions) fail(path, "regions", "too many regions");
  for (size_t i = 0; i < regions.size(); ++i) {
    const std::string field = "regions[" + std::to_string(i) + "]";
    const json& r = regions[i];
    const double id = number(path, member(path, r, field, "id"), field + ".id");
    if (id != std::floor(id) || std::abs(id) > 2e9) fail(path, field + ".id", "expected an integer");
    const auto plane = numbers(path, member(path, r, field, "plane"), field + ".plane", 4);
    RegionInput base;
    base.id = static_cast<int>(id);
    base.plane_W = Eigen::Vector4d(plane[0], plane[1], plane[2], plane[3]);
    std::vector<std::pair<std::string, const json*>> pieces;
    for (const char* key : {"convex_polygons", "convex_pieces"}) {
      auto it = r.find(key);
      if (it == r.end()) continue;
      if (!it->is_array()) fail(path, field + "." + key, "expected an array of polygons");
      for (size_t k = 0; k < it->size(); ++k)
        pieces.push_back({field + "." + key + "[" + std::to_string(k) + "]", &(*it)[k]});
    }
    if (pieces.empty()) {
      auto it = r.find("hull");
      if (it == r.end()) fail(path, field, "has none of convex_polygons, convex_pieces, hull");
      pieces.push_back({field + ".hull", &*it});
    }
    for (const auto& [where, poly] : pieces) {
      RegionInput in = base;
      in.polygon_W = polygon(path, *poly, where);
      out.regions.push_back(std::move(in));
    }
  }
  auto start = doc.find("start");
  if (start != doc.end()) {
    const auto p = numbers(path, member(path, *start, "start", "position"), "start.position", 3);
    const double yaw = number(path, member(path, *start, "start", "yaw"), "start.yaw");
    const Eigen::Vector3d mid(p[0], p[1], p[2]);
    out.start_left = side_foot(mid, yaw, 0.5 * nominal_width_m);
    out.start_right = side_foot(mid, yaw, -0.5 * nominal_width_m);
  }
  auto goal = doc.find("goal");
  if (goal != doc.end()) {
    const auto p = numbers(path, member(path, *goal, "goal", "position"), "goal.position", 3);
    Goal g;
    g.p_W = Eigen::Vector3d(p[0], p[1], p[2]);
    g.yaw_rad = number(path, member(path, *goal, "goal", "yaw"), "goal.yaw");
    out.goal = g;
  }
  return out;
}

void read_start(const std::string& path, FootPose* left, FootPose* right, std::optional<Foot>* first_foot) {
  const json doc = load(path);
  for (const char* side : {"left", "right"}) {
    const auto v = numbers(path, member(path, doc, "(root)", side), side, 4);
    FootPose& f = std::string(side) == "left" ? *left : *right;
    f.p_W = Eigen::Vector3d(v[0], v[1], v[2]);
    f.yaw_rad = v[3];
  }
  if (first_foot && doc.is_object() && doc.contains("first_foot")) {
    const json& v = doc["first_foot"];
    if (!v.is_string() || (v != "left" && v != "right"))
      throw InvalidInput(path + ": first_foot: expected \"left\" or \"right\"");
    *first_foot = v == "left" ? Foot::kLeft : Foot::kRight;
  }
}

Goal read_goal(const std::string& path) {
  const json doc = load(path);
  Goal g;
  const auto p = numbers(path, member(path, doc, "(root)", "position"), "position", 3);
  g.p_W = Eigen::Vector3d(p[0], p[1], p[2]);
  g.yaw_rad = number(path, member(path, doc, "(root)", "yaw"), "yaw");
  return g;
}

std::string plan_to_json(const Plan& plan) {
  json doc;
  doc["status"] = status_name(plan.status);
  doc["cost"] = plan.cost;
  doc["gap"] = plan.gap;
  doc["solve_ms"] = plan.solve_ms;
  json steps = json::array();
  for (const PlannedStep& s : plan.steps) {
    steps.push_back({{"foot", foot_name(s.foot)},
                     {"position", {s.p_W.x(), s.p_W.y(), s.p_W.z()}},
                     {"rpy", {s.rpy_rad.x(), s.rpy_rad.y(), s.rpy_rad.z()}},
                     {"region", s.region_id}});
  }
  doc["steps"] = steps;
  doc["nodes"] = plan.nodes;
  if (!plan.message.empty()) doc["message"] = plan.message;
  return doc.dump(1);
}

void write_plan(const std::string& path, const Plan& plan) {
  std::ofstream out(path);
  if (!out) throw InvalidInput(path + ": cannot write");
  out << plan_to_json(plan) << "\n";
  if (!out) throw InvalidInput(path + ": write failed");
}

Plan read_plan(const std::string& path) {
  const json doc = load(path);
  Plan plan;
  const json& status_field = member(path, doc, "(root)", "status");
  if (!status_field.is_string()) fail(path, "status", "expected a string");
  const std::string status = status_field.get<std::string>();
  for (PlanStatus s : {PlanStatus::kOptimal, PlanStatus::kFeasible, PlanStatus::kInfeasible, PlanStatus::kTimeout})
    if (status == status_name(s)) plan.status = s;
  plan.cost = number(path, member(path, doc, "(root)", "cost"), "cost");
  const json& steps = member(path, doc, "(root)", "steps");
  if (!steps.is_array()) fail(path, "steps", "expected an array");
  for (size_t i = 0; i < steps.size(); ++i) {
    const std::string field = "steps[" + std::to_string(i) + "]";
    PlannedStep s;
    const json& foot = member(path, steps[i], field, "foot");
    if (!foot.is_string() || (foot != "left" && foot != "right")) fail(path, field + ".foot", "expected \"left\" or \"right\"");
    s.foot = foot == "left" ? Foot::kLeft : Foot::kRight;
    const auto p = numbers(path, member(path, steps[i], field, "position"), field + ".position", 3);
    const auto r = numbers(path, member(path, steps[i], field, "rpy"), field + ".rpy", 3);
    s.p_W = Eigen::Vector3d(p[0], p[1], p[2]);
    s.rpy_rad = Eigen::Vector3d(r[0], r[1], r[2]);
    s.region_id = static_cast<int>(number(path, member(path, steps[i], field, "region"), field + ".region"));
    plan.steps.push_back(s);
  }
  return plan;
}

}  // namespace foothold::footstep_planner

// JSON files of the one-shot planner (formats in issue 6). Every reader throws
// foothold::InvalidInput with a message "<file>: <field>: <problem>".
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <optional>
#include <string>

namespace foothold::footstep_planner {

/// What a regions file holds: the regions and, for the IHMC format, a start and a goal.
struct RegionsFile {
  std::vector<RegionInput> regions;
  std::optional<FootPose> start_left, start_right;  ///< IHMC: start pose ± half the nominal width
  std::optional<Goal> goal;
};

/// Reads segmentation's format (regions[].plane + convex_pieces, or hull when there are no
/// pieces; every piece keeps its region's id) or the IHMC format (regions[].plane +
/// convex_polygons, plus start and goal). `nominal_width_m` places the IHMC start feet.
RegionsFile read_regions(const std::string& path, double nominal_width_m);

/// {"left":[x,y,z,yaw],"right":[x,y,z,yaw]} and optionally "first_foot": "left" | "right",
/// the foot that must step first (a live re-plan while the other foot swings), into
/// `first_foot` when given.
void read_start(const std::string& path, FootPose* left, FootPose* right,
                std::optional<Foot>* first_foot = nullptr);
/// {"position":[x,y,z],"yaw":rad}
Goal read_goal(const std::string& path);

/// {"status","cost","gap","solve_ms","steps":[{"foot","position","rpy","region"}],"message"}
std::string plan_to_json(const Plan& plan);
void write_plan(const std::string& path, const Plan& plan);
/// Reads plan.json back (warm starts, tests). Region indices are left at -1.
Plan read_plan(const std::string& path);

}  // namespace foothold::footstep_planner

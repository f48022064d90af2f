// Turning perception into a footstep-plan request: planar regions -> IRIS regions in
// (x, y, yaw) shrunk for the foot, the carrot-on-a-stick goal, the request itself, and the
// checks a plan must pass before it is committed.
#pragma once

#include <Eigen/Geometry>

#include <drc/footstep_plan_request_t.hpp>
#include <drc/footstep_plan_t.hpp>
#include <drc/iris_region_t.hpp>
#include <foothold/planar_region_list_t.hpp>

#include <string>
#include <optional>
#include <vector>

#include "foothold/task_executor/stack.hpp"

namespace foothold::task_executor {

struct PlanningOptions {
  double foot_length_m = 0.25;       // Atlas sole, along the foot's x
  double foot_width_m = 0.15;        // along the foot's y
  // IRIS regions: either the convex piece itself (the planner keeps the whole foot inside, as
  // footstep-planner does) or, shrink_for_foot, the set of foot centres and yaws for which
  // the whole foot is inside, for yaw within yaw_window_rad of the heading.
  bool shrink_for_foot = false;
  // Segmented edges are uncertain by a centimetre or two and atlas-sim falls below 90 %
  // support: every region edge is moved this far inwards first.
  double edge_margin_m = 0.02;
  double yaw_window_rad = 0.4;
  double max_slope_deg = 25.0;       // steeper regions are not walkable (atlas-sim falls)
  double min_region_area_m2 = 0.02;  // smaller pieces cannot hold a foot anyway
  double carrot_distance_m = 1.0;    // navigation goal this far ahead (thesis Algorithm 3)
  int max_num_steps = 6;             // short horizon: only the first steps normally run
  int min_num_steps = 1;
  double nom_step_width_m = 0.26;
  double min_step_width_m = 0.18;
  double max_step_width_m = 0.38;
  // Recovery: standing still after failed re-plans, the planner may use more of the legs'
  // reach than the comfortable nominal limits (atlas-sim: 0.10 to 0.50 m). A plan that
  // leaves one foot 0.34 m ahead beside a crack can have no next step within 0.18-0.38 m.
  double recovery_min_step_width_m = 0.16;  // soles 0.15 m wide: 1 cm apart side by side
  double recovery_max_step_width_m = 0.47;
  // ... and forward reach (atlas-bridge 0.40, atlas-sim topples beyond 0.45): a stance at the
  // back of a lab row-10 block, 21 cm from the next row's tops, is a 0.355 m step from them
  // once the 5 cm obstacle margin stands behind them.
  double recovery_max_forward_step_m = 0.38;
  double nom_forward_step_m = 0.25;
  double max_forward_step_m = 0.35;
  double nom_upward_step_m = 0.25;
  double nom_downward_step_m = 0.25;
  double step_height_m = 0.10;       // swing apex above the higher foothold
  // Commit checks, a last line of defence after the planner's own validation.
  double max_step_distance_m = 0.60;  // between consecutive foot centres (either foot)
  double max_step_dz_m = 0.26;
};

/// IRIS regions for the walkable convex pieces (or hulls) of `regions`, as A [x y yaw]^T <= b
/// on the piece's plane. With shrink_for_foot, a foot centred at (x, y) with that yaw lies
/// wholly inside the piece (projected on xy) for yaw within yaw_window_rad of heading_rad;
/// without, the rows are the piece's own edges (no yaw term). Every edge first moves in by
/// edge_margin_m, less where the piece is barely wider than a foot. Pieces too steep are
/// left out; with shrink_for_foot so are those too small or too narrow for the foot, while
/// without it they go to the planner, which drops them as footholds but keeps them as
/// terrain standing on the regions below.
std::vector<drc::iris_region_t> make_iris_regions(const foothold::planar_region_list_t& regions,
                                                  double heading_rad, const PlanningOptions& options);

/// The soles of the stance as two regions: where the robot stands holds it, whether or not
/// the sensors see it (the LIDAR rarely sees under its own feet), so a plan can always start.
std::vector<drc::iris_region_t> stance_iris_regions(const Stance& stance, double heading_rad,
                                                    const PlanningOptions& options);

/// The stance soles anchored where each foot first landed on its foothold. Stepping in place
/// re-lands a foot anywhere in its sole region (the sole plus 1 cm), and the nominal stance
/// width pulls it the same way every time: on a fast lab walk a left foot crept 7 cm across
/// its tilted block in ten in-place steps, onto the next block, and swung into it. Each
/// region here is that foot's sole region clipped to the one of its first landing, so
/// in-place steps cannot add up; a foot that lands outside its anchor's region re-anchors.
class SoleAnchors {
 public:
  /// As stance_iris_regions, each sole region within its anchor's. Always holds the feet.
  std::vector<drc::iris_region_t> regions(const Stance& stance, double heading_rad, const PlanningOptions& options);

 private:
  std::optional<Eigen::Isometry3d> left_W_, right_W_;
};

/// The regions the feet stand on, from the plans that placed them. The sensors rarely see
/// the ground around the robot's own feet (the legs hide it: a stair tread under a foot comes
/// out as slivers too small for the other foot), but the snapshot that planned each foothold
/// did, and the planner may use that region again.
class FootholdMemory {
 public:
  /// Keeps what is under `stance` (the stance the plan starts from) and adds each step of a
  /// committed plan with the iris region it was assigned to, except steps in place (within
  /// 3 cm of that foot in `stance`): the foothold they re-land on is already remembered, and
  /// remembering their sole regions would let repeated in-place steps creep.
  void on_commit(const drc::footstep_plan_t& plan, const Stance& stance);
  /// The remembered regions of the footholds `stance` stands on: a remembered step of the
  /// same foot within 3 cm of it.
  std::vector<drc::iris_region_t> under(const Stance& stance) const;

 private:
  struct Held {
    bool right = false;
    Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
    drc::iris_region_t region;
  };
  std::vector<const Held*> matching(const Stance& stance) const;
  std::vector<Held> held_;
};

/// True when the stance `plan` ends in is less than `progress_m` closer to goal_xy than
/// `stance`, turned at most 0.2 rad from it and not within goal_tolerance_m of the goal: a
/// plan that takes the robot nowhere.
bool goes_nowhere(const drc::footstep_plan_t& plan, const Stance& stance, const Eigen::Vector2d& goal_xy,
                  double progress_m, double goal_tolerance_m);

/// The navigation goal: `distance_m` from the stance toward the course goal (or the goal
/// itself when closer), facing along that direction; z from the stance.
Eigen::Isometry3d carrot_goal(const Eigen::Isometry3d& stance_W, const Eigen::Vector2d& goal_xy,
                              double distance_m);

/// `carrot_W` moved onto walkable terrain: when no walkable piece of `regions` (slope
/// within options.max_slope_deg) holds a sole-sized rectangle centred on it along its
/// heading (the foot grown by options.edge_margin_m), the nearest point along that heading
/// (forward first at each distance, 2 cm apart, up to `search_m` either way) where one
/// does, with z on that piece's plane; unchanged when there is none. A carrot in a gap, on
/// a crease band or on an edge no stance can centre on makes the planner run to its deadline
/// every time without proving anything.
Eigen::Isometry3d snap_carrot(const Eigen::Isometry3d& carrot_W, const foothold::planar_region_list_t& regions,
                              const PlanningOptions& options, double search_m = 0.5);

/// A request from `start` to `goal_W` over `iris_regions`. The two start feet travel in
/// existing_steps (left, then right, in contact); `lead_right` picks the first foot to move
/// (-1 lets the planner choose). utime identifies the request.
drc::footstep_plan_request_t make_plan_request(const Stance& start, int lead_right,
                                               const Eigen::Isometry3d& goal_W,
                                               std::vector<drc::iris_region_t> iris_regions,
                                               const PlanningOptions& options, int64_t utime);

/// Checks a plan before it is committed: steps finite, alternating, the first one for
/// `first_right` (-1: either), each within reach of the previous foothold. Returns an empty
/// string when valid, else the reason in plain words.
std::string check_plan(const drc::footstep_plan_t& plan, const Stance& start, int first_right,
                       const PlanningOptions& options);

}  // namespace foothold::task_executor

// Problem and plan types of the footstep planner (Deits & Tedrake 2014). World frame,
// z up, metres and radians throughout; yaw is about world z.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace foothold::footstep_planner {

enum class Foot { kLeft, kRight };

inline const char* foot_name(Foot foot) { return foot == Foot::kLeft ? "left" : "right"; }
inline Foot other(Foot foot) { return foot == Foot::kLeft ? Foot::kRight : Foot::kLeft; }
/// +1 for the left foot, -1 for the right: the left foot stands at +y of the right one.
inline double side_sign(Foot foot) { return foot == Foot::kLeft ? 1.0 : -1.0; }

/// One convex planar region as it comes from a file or a message.
struct RegionInput {
  int id = 0;                          ///< caller's id (several pieces may share it)
  Eigen::Vector4d plane_W{0, 0, 1, 0};  ///< unit normal n and d with n·p + d = 0
  std::vector<Eigen::Vector3d> polygon_W;  ///< convex polygon vertices on the plane, either order
  /// Only says where a start foot stands (the executor's stance soles: the sensors rarely
  /// see under the feet): it holds that foot, but is no solid terrain that would cut the
  /// regions below it. On a stair tread the sole overhangs the nose by a centimetre or two,
  /// and as terrain above it cut the tread below to less than a sole's length.
  bool start_sole = false;
};

/// A foot pose on the ground: sole centre position and yaw.
struct FootPose {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

struct Goal {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< centre between the feet; z is not costed
  double yaw_rad = 0.0;
};

struct Problem {
  std::vector<RegionInput> regions;
  FootPose start_left;
  FootPose start_right;
  Goal goal;
  /// The foot that must take the first step (a re-plan while the other foot swings); empty:
  /// the planner chooses.
  std::optional<Foot> first_foot;
};

/// Atlas defaults from the issue (Deits & Tedrake's DRC parameters). All lengths in metres
/// relative to the stance foot's frame; yaw limits are per foot side (outward = away from
/// the other foot: counter-clockwise for the left foot).
struct PlannerParams {
  double foot_length_m = 0.25;
  double foot_width_m = 0.15;
  double nominal_forward_m = 0.25;
  double max_forward_m = 0.35;
  double max_backward_m = 0.20;
  double min_width_m = 0.18;
  double nominal_width_m = 0.26;
  double max_width_m = 0.38;
  double yaw_outward_rad = 0.39269908169872414;  ///< π/8
  double yaw_inward_rad = 0.01;
  /// Reach model inside the box above: false, the lens of two discs through the box's
  /// side midpoints (Deits & Tedrake's two-circle inner approximation; the model the Bonmin
  /// reference solves); true, four 1 m discs with their apexes on the box's sides (a
  /// rounded box that keeps most of the corners: shorter, cheaper plans).
  bool rounded_reach = false;
  double max_step_up_m = 0.25;
  double max_step_down_m = 0.25;
  int max_steps = 10;
  int min_steps = 1;
  /// Plans allowed more steps than this follow a guide (a best-first search over exact
  /// footholds to the goal) with mixed-integer windows along it (valid, not proven
  /// optimal); a short guide lets one window of this many steps try the goal directly.
  int horizon_steps = 10;
  /// Steps per window along the guide of such a long plan: each re-plans that many of the
  /// guide's steps as a small mixed-integer problem aimed at the guide's stance after them.
  int window_steps = 6;
  /// Cost weights on [x y z roll pitch yaw] of each step relative to the previous foot's
  /// nominal placement (roll and pitch follow the terrain and are not costed).
  double relative_weights[6] = {1, 1, 1, 0, 0, 0.05};
  /// Same for the last step, whose nominal placement is beside the previous foot.
  double final_relative_weights[6] = {10, 10, 10, 0, 0, 1};
  /// Weights on the last two steps' offset from their goal poses.
  double goal_weights[6] = {1000, 1000, 0, 0, 0, 100};
  /// Cost of each step taken (the reward of a trimmed step): it makes the planner pick the
  /// smallest number of steps that reaches the goal about as well.
  double step_cost = 0.1;
  /// Regions whose normal is more than this from vertical are not walkable.
  double max_slope_rad = 0.4363323129985824;  ///< 25°: atlas-sim falls on steeper faces
  /// Width of a yaw sector of the piecewise-linear sin/cos (π/8).
  double yaw_sector_rad = 0.39269908169872414;
  /// Deadline for one solve; on expiry the best valid plan found is returned.
  double timeout_s = 0.3;
  /// A goal that lies on a region counts as reached when the final stance's centre is
  /// this close to it; otherwise the plan is reported infeasible or timeout (with its steps).
  double goal_tolerance_m = 0.1;
  /// A lower region is kept this far (xy) from terrain standing on it: segmented polygons lie
  /// a few centimetres inside the true edges, and a foot beside a block must not touch it.
  double obstacle_margin_m = 0.06;
  /// Where the lower piece leaves room beyond that cut (more than a foot length, the edge
  /// margin and half a centimetre), the margin grows to this, by at most what the room
  /// allows: fused stereo puts top edges up to 4 cm inside, while a stair tread has only its
  /// 2 cm to give. At or below obstacle_margin_m it is off.
  double obstacle_margin_wide_m = 0.0;
  /// A tilted top's side face, square to it, leans out over the region below as it goes
  /// down, at most this far along the face (the cut grows by its lean times this): a
  /// standard cinder block is 0.2 m (8 in) on its longest short side.
  double max_leaning_face_m = 0.2;
  /// Every region edge moves in this far once the terrain above is cut out (segmented edges
  /// are uncertain by a centimetre or two, and atlas-sim falls below 90 % support), less on
  /// pieces barely longer than the foot. 0 takes the polygons as exact (the IHMC sets).
  double edge_margin_m = 0.0;
  /// A goal the region graph proves out of reach (no chain of regions, or more steps than
  /// max_steps) is infeasible at once; with this set the plan still approaches it as far as
  /// the regions allow (status infeasible, with steps): a walking robot steps on towards
  /// terrain it has not seen well enough yet.
  bool approach_unreachable_goal = false;
  /// Relative optimality gap at which the search stops and calls the plan optimal.
  double relative_gap = 1e-3;
  /// Threads of the branch-and-bound's best-first phase. With 2 or more it runs in rounds
  /// whose result (plan, cost, nodes) does not depend on thread timing or on how many
  /// threads there are; 1 searches on the calling thread alone, in the order of one thread.
  int threads = 2;
};

enum class PlanStatus { kOptimal, kFeasible, kInfeasible, kTimeout };
/// "optimal": proven within relative_gap. "feasible": a valid plan, optimality not proven
/// before the deadline. "timeout": the deadline passed before a valid plan reaching the
/// goal was found, or a long plan stops short of it (its guide found no way within its
/// search and the plan walks to the nearest stance found; nothing proven either way). "infeasible": proven that no plan reaches the goal, or the input leaves
/// nothing to plan on (see message). With infeasible or timeout, `steps` may still hold the
/// best valid plan towards the goal (never when the input itself was unusable).
const char* status_name(PlanStatus status);

struct PlannedStep {
  Foot foot = Foot::kLeft;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();  ///< R = Rz(yaw)Ry(pitch)Rx(roll), sole normal = plane normal
  int region_id = -1;     ///< RegionInput::id
  int region_index = -1;  ///< index into Problem::regions
};

struct Plan {
  PlanStatus status = PlanStatus::kInfeasible;
  double cost = 0.0;
  double gap = 0.0;  ///< (cost - lower bound) / |cost|; 0 when optimal
  double solve_ms = 0.0;
  std::vector<PlannedStep> steps;  ///< after the two start feet, alternating
  std::string message;             ///< why, for infeasible / timeout / ignored input
  long nodes = 0;                  ///< branch-and-bound nodes solved
  long qp_iterations = 0;          ///< interior-point iterations over all nodes
  long qp_failures = 0;            ///< node QPs that did not converge (their dual bound was kept)
  long helper_nodes = 0;           ///< of `nodes`, those solved on helper threads (PlannerParams::threads)
};

}  // namespace foothold::footstep_planner

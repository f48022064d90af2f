// Geometry of the fast path's mixed-integer model, rebuilt for the reference solvers (Bonmin
// and the Ipopt refinement) so that they optimise exactly the same problem: yaw sectors about
// the start stance's mean yaw, the chord error bound, the two-disc reach lens, the goal poses
// and the region-graph reachability. Everything here mirrors planner.cpp's definitions; the
// comparison test (tests/footstep_planner/test_bonmin.cpp) fails when the two drift apart.
#pragma once

#include "foothold/footstep_planner/planner.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace foothold::footstep_planner::mi {

struct Geometry {
  Geometry(const Problem& problem, const PlannerParams& params);

  double theta_ref = 0.0;   ///< yaw of sector 0's centre: the start stance's mean yaw
  double w = 0.0;           ///< sector width, rad
  double e = 0.0;           ///< worst |chord - (cos, sin)| over one sector
  double reach_max = 0.0;   ///< farthest any step reaches from the stance foot, m
  double goal_yaw = 0.0;    ///< goal yaw unwrapped near theta_ref
  /// The reach set is the intersection of these discs (each an inscribed polygon in the
  /// mixed-integer model): centres in the stance foot's frame for a left step (mirror y for
  /// a right one). PlannerParams::rounded_reach picks the four-disc rounded box.
  struct Disc {
    Eigen::Vector2d c;
    double r;
    int sides;
  };
  std::vector<Disc> discs;
  Eigen::Vector2d corner[4];  ///< sole corners in the foot frame
  FootPose start[2];          ///< left, right; yaw unwrapped near theta_ref

  const FootPose& start_of(Foot f) const { return start[f == Foot::kLeft ? 0 : 1]; }
  int sector_of(double theta) const;
  double sector_lo(int k) const { return theta_ref + (k - 0.5) * w; }
  double sector_hi(int k) const { return theta_ref + (k + 0.5) * w; }
  /// The chord of sector k: (c, s) = (gc, gs)·θ + (c0, s0).
  void chord(int k, double* gc, double* c0, double* gs, double* s0) const;
  /// Yaw change limits of a step of `moving`, relative to the stance foot.
  void yaw_limits(Foot moving, double* dmin, double* dmax) const;
  /// Where the goal wants foot `f`: half the nominal width beside the goal point.
  Eigen::Vector2d goal_foot(Foot f) const;

 private:
  const Problem& problem_;
  const PlannerParams& params_;
};

/// Distance between the foot-centre boxes of two regions (a lower bound on any step between them).
double box_distance(const Region& a, const Region& b);

/// Minimum number of steps after which a foot can stand on each region (breadth-first over
/// the regions' foot-centre boxes from either start foot, within reach and step height);
/// -1 where no chain of regions leads there. Never larger than the truth.
std::vector<int> steps_to_regions(const std::vector<Region>& regions, const Geometry& g,
                                  const PlannerParams& params);

/// planner.cpp's lower bound on the steps to a stance at the goal (-1: unreachable).
int steps_to_goal_lower_bound(const std::vector<Region>& regions, const std::vector<int>& depth,
                              const Problem& problem, const Geometry& g);

/// The input checks the fast path makes before searching; "" when the problem can be planned.
std::string unusable_input(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions);

/// Distance (xy) from the final stance's centre to the goal point.
double goal_miss_m(const Problem& problem, const std::vector<PlannedStep>& steps);

}  // namespace foothold::footstep_planner::mi

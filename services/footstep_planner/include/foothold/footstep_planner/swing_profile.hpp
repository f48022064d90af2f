// The terrain a swinging foot passes over, and the swing apex that clears it.
//
// The planner places footholds on regions but the controller still has to carry the foot
// from one foothold to the next: stepping from a low pallet onto a ramp whose near edge
// stands higher than either foothold, a 10 cm apex above the higher foothold drives the
// toe into that edge. This is the planner's share of Drake's swing planning: the highest
// terrain under the sole along its path, from the same regions the plan stands on.
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <vector>

namespace foothold::footstep_planner {

struct SwingOptions {
  double foot_length_m = 0.25;
  double foot_width_m = 0.15;
  /// The sole is grown by this much on every side: the controller tracks its path to a
  /// centimetre or two, and region edges are as uncertain.
  double sole_margin_m = 0.03;
  /// The sole's lowest point at the apex stays this far above the highest terrain under it.
  double clearance_m = 0.05;
  /// Samples along the path, at most this far apart (xy).
  double sample_spacing_m = 0.02;
  /// Regions whose normal is further than this from vertical are walls or noise, not
  /// something a sole sweeps over (their z over xy is ill-defined).
  double max_tilt_rad = 1.2;
};

/// The terrain under one swing: samples from liftoff (path distance 0) to touchdown.
struct SwingProfile {
  std::vector<float> path_dist_m;  ///< along the straight xy path of the sole centre
  std::vector<float> height_m;     ///< highest region point under the grown sole there, world z
  /// Apex of the sole centre above the higher of its two footholds that keeps the sole
  /// clearance_m above every sample; 0 where the footholds themselves are the highest
  /// terrain (the controller's own default then applies).
  double apex_height_m = 0.0;
};

/// One profile per planned step, each from the same foot's previous placement (the start
/// stance for its first step) to the step. Samples with no region under the sole (a gap)
/// are left out. Regions are taken as given: every piece counts, foothold or not.
std::vector<SwingProfile> swing_profiles(const Problem& problem, const std::vector<PlannedStep>& steps,
                                         const SwingOptions& options = {});

}  // namespace foothold::footstep_planner

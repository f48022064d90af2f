// Every parameter of terrain segmentation (thesis Algorithm 1 and 2), in one struct.
// Defaults marked "thesis" are the values of Marion's thesis (Sec. 3 and 4.1.1); the others
// were chosen on the real terrain_med.pcd and the simulator's sweeps and are documented here.
#pragma once

#include "foothold/terrain_segmentation/crack_split.hpp"
#include <cstddef>

namespace foothold::terrain_segmentation {

struct SegmentationOptions {
  /// Worker threads for the per-point stages (the target machine has two cores).
  int threads = 2;

  /// Optional horizontal crop around the stance frame, applied before anything else.
  struct Crop {
    double radius_m = 0.0;  // 0: no crop
  } crop;

  /// Step 1: voxel-grid downsampling (one centroid per occupied voxel).
  struct Voxel {
    double leaf_m = 0.005;                 // thesis: 0.5 cm
    std::size_t max_points = 1'000'000;    // after downsampling; the leaf doubles until it fits
    std::size_t max_input_points = 50'000'000;  // larger inputs are refused
  } voxel;

  /// Without a known gravity direction, "up" is the normal of the dominant plane (RANSAC).
  struct Up {
    int iterations = 300;
    double inlier_m = 0.02;         // point-to-plane distance counted as support
    double max_tilt_deg = 45.0;     // candidate planes tilted more than this from the cloud's z are ignored
    int sample_points = 4000;       // RANSAC runs on an evenly strided subset of this size
  } up;

  /// Step 2: ground removal. z5 = `percentile` of the heights; RANSAC plane among the points
  /// within z5 +- band_m; every point within inlier_m of that plane is removed.
  struct Ground {
    enum class Mode {
      kBand,    // thesis: RANSAC only among the points near z5
      kNoBand,  // RANSAC on all points, for sloped ground
      kOff,     // keep the ground
    };
    Mode mode = Mode::kBand;
    double percentile = 0.05;       // thesis: 5th percentile
    double band_m = 0.05;           // thesis: 5 cm
    double inlier_m = 0.02;         // removed when closer than this to the ground plane
    double max_tilt_deg = 20.0;     // ground planes tilted more than this from up are rejected
    int iterations = 200;
    int sample_points = 4000;
    bool report_as_region = false;  // also output the ground (its outline wraps the blocks)
  } ground;

  /// Neighbourhoods shared by the normals (step 3) and region growing (step 5).
  struct Neighborhood {
    double radius_m = 0.05;   // thesis: 5 cm
    int max_neighbors = 24;   // dense neighbourhoods are subsampled, evenly over the ball
  } neighborhood;

  /// Step 3: robust normals. For each point: `ransac_iterations` planes through the point and
  /// two random neighbours; the one that explains the neighbours best wins (MSAC: residuals
  /// truncated at inlier_m, which beats a plain count beside edges), and its inliers within
  /// inlier_m get a least-squares fit. robust = false gives plain least-squares (PCA) normals.
  struct Normals {
    bool robust = true;
    int ransac_iterations = 12;
    double inlier_m = 0.01;
    /// Stop early once a plane explains this fraction of the neighbourhood (flat interior).
    double early_exit_fraction = 0.9;
    /// Fewer neighbours: the point gets no normal and is filtered out. Three is what the
    /// RANSAC needs (the point and two neighbours propose a plane, a third votes). Block tops
    /// 3 to 7 m out are sampled in scan lines 4 to 8 cm apart, where many returns have 3 or 4
    /// neighbours within 5 cm: at 5 (the value before) a quarter to half of such a face was
    /// dropped here, its far rows first (IoU 0.48 to 0.79 on the simulated DRC pallets).
    /// Their noisier normals cost nothing: growing still needs them within eps_a of the plane.
    int min_neighbors = 3;
  } normals;

  /// Step 4: keep points whose normal is within max_angle_deg of up.
  struct Filter {
    bool enabled = true;            // false: keep every plane, walls included
    double max_angle_deg = 25.0;    // thesis: 25 deg
  } filter;

  /// Step 5: planar region growing (Algorithm 2).
  struct Grow {
    double max_plane_distance_m = 0.015;  // eps_d: neighbour to current plane estimate
    double max_angle_deg = 10.0;          // eps_a: neighbour normal to plane normal
    int min_points = 40;                  // smaller regions are discarded
    /// Where LIDAR noise gives points of one face normals beyond eps_a, growing leaves that
    /// face in one large region and many small fragments (60 per sweep on the simulated
    /// courses): absorb a fragment into an adjacent larger region when its points lie within
    /// eps_d of that region's plane.
    bool absorb_fragments = true;
    /// A fragment is absorbed only where the surface around its points lies on the region's
    /// plane too: 8 in 10 of its points need the centroid of their neighbourhood (all their
    /// neighbours, eligible or not) within this of the plane. Averaging ~25 neighbours cuts
    /// the LIDAR's centimetre noise to 1.5 mm (median; 4 mm at the 90th percentile on the
    /// simulated sweeps), so this sees a strip just over a crease, which the points' own
    /// distances do not: 10 deg off, the surface leaves the plane by only 1.5 cm 8.6 cm past
    /// the crease, and absorbing strip after strip tilted one region over a whole ramp
    /// (1.2 m past its face on the DRC course). 0 disables.
    double fragment_centroid_distance_m = 0.005;
    /// Creases: two adjacent regions at least min_crease_angle_deg apart whose boundary
    /// runs along the line where their planes meet (within 20 deg and 1.5 cm) are cut along
    /// it; a point on the other's side goes to the other (within eps_d of its plane) or to
    /// none. Growing alone lets a region run over a crease until the distance test fails
    /// (5 cm at 16 deg, 8.6 cm at 10 deg), and the footstep planner then puts a foot across
    /// it (the simulated DRC peak's ridge: 85.7 % support, a fall).
    bool split_creases = true;
    double min_crease_angle_deg = 3.0;
    /// Last, a region lets go of its points whose neighbourhood centroid (eligible
    /// neighbours) lies farther than this (or three times the centroid's own noise,
    /// rms / sqrt(neighbours + 1)) from its final plane: the surface there is not the
    /// region's, as in a strip over a crease that the line cut did not see. 0 disables.
    double release_centroid_distance_m = 0.006;
    /// Growing's normal test (and a seed's first plane) takes the mean normal of a point's
    /// eligible neighbourhood, not its own. The LIDAR's 1 cm range noise puts a point's own
    /// normal 4 to 6 deg off per axis on a flat top, with a heavy tail: growing turned many
    /// of a top's points away (row 11 of the lab course in fragments tilted 3 to 8 deg, or
    /// not at all), while where a block rolled 15 deg meets a flat top at the same height
    /// enough flat points passed eps_a against the rolled plane, within eps_d of it along the
    /// edge, for that region to run along the flat top. The mean of ~25 normals has a fifth
    /// of the noise. Off by default: the mean also blurs creases (with the walking overlay the
    /// simulated DRC peak's pieces then reach 4.6 cm past its 8 deg ridge, 3.6 cm together with
    /// normals.inlier_m 0.02, where 1.5 cm is the limit). With normals.inlier_m 0.02 it is what
    /// the lab course's LIDAR sweeps need (README, "Junctions").
    bool smooth_normals = false;
    /// Before growing, a point at the foot of a steep face rising beside it (a stair riser,
    /// the side of a taller block) is left out: the centroid of its neighbours that have a
    /// normal lies more than this above the centroid of its eligible ones, along its normal.
    /// Such returns are on the riser (up to eps_d above the tread, with the tread's normal:
    /// most of their neighbours are on it) or within 2 to 3 cm of it; in a tread they put its
    /// back 2 to 3 cm into the riser, and strung along the riser they grow strips of their
    /// own, 1 to 4 deg off (the simulated stairs from the foot of the flight: tread 3 split
    /// in two). At a convex edge the lift is negative; points without a normal (sparse far
    /// returns) are not counted, so far faces lose nothing. 4 to 10 mm end those strips; the
    /// near-field tests hold at 5 and at 8 to 10 mm (README, "Quality"). 0 disables.
    double min_foot_lift_m = 0.005;
    /// A link longer than this (xy) joins a point to a region, or makes two regions adjacent
    /// for absorb_fragments, only over the surface: near a quarter, half and three quarters
    /// of the way along it (within a quarter of its length) lie returns with a normal within
    /// eps_d of the plane there. With whole noisy tops (smooth_normals) coplanar blocks
    /// otherwise grow across the 4-5 cm cracks between them (neighbourhoods reach 5 cm), and
    /// a crack seen from the far side shows too little of its wall for the crack cut: the lab
    /// course's rows 7-8 seen from rows 9-10 came out with pieces 120-430 cm2 over the cracks
    /// (README, "Noisy tops and cracks"). 0 (the default, as the thesis) disables: far tops
    /// sampled in scan lines 4-8 cm apart are linked only across the empty stripes between
    /// the lines, and the walking stack, which enables it, crops at 2 m.
    double max_gap_m = 0.0;
  } grow;

  /// Step 6: polygons.
  struct Polygons {
    double min_area_m2 = 0.01;       // regions whose hull is smaller are dropped
    double min_width_m = 0.05;       // ... and regions whose rectangle is narrower (single far
                                     // scan lines: no foot fits)
    double alpha_m = 0.05;           // alpha-shape radius of the concave outline
    double outline_resolution_m = 0.005;  // raster cell of the outline computation
    double simplify_m = 0.01;        // outline simplification tolerance
    double notch_depth_m = 0.06;     // tau (thesis 4.1.1): deeper notches split the region
    double min_piece_area_m2 = 0.005;  // convex pieces smaller than this are dropped
    CrackOptions cracks;             // pieces cut where the cloud shows a crack below them
  } polygons;
};

}  // namespace foothold::terrain_segmentation

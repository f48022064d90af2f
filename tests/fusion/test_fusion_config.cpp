// Fusion's camera and head against the simulator's under the walking overlays: if they
// disagree, every fused surface is displaced (a neck 15 deg off puts the ground 0.3 m low).
#include <gtest/gtest.h>

#include <foothold/common/config.hpp>

#include <cmath>
#include <string>

#include "foothold/fusion/options_config.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"

namespace {

namespace ff = foothold::fusion;
namespace fm = foothold::multisense_sim;

void expect_same_camera(const std::string& overlay) {
  ff::FusionConfig fusion = ff::load_fusion_config(foothold::config_path("walking/fusion.yaml"));
  ff::apply_sensor_config(foothold::config_path(overlay), &fusion);
  const fm::SimOptions sim = fm::SimOptions::from_config(foothold::Config::load(foothold::config_path(overlay)));
  const Eigen::Isometry3d X_PC_fusion = fusion.X_PH * fusion.X_HC;
  const Eigen::Isometry3d X_PC_sim = sim.robot.X_PH * sim.robot.X_HC;
  EXPECT_TRUE(X_PC_fusion.isApprox(X_PC_sim, 1e-9)) << overlay << ": camera in pelvis\nfusion\n"
                                                     << X_PC_fusion.matrix() << "\nsimulator\n"
                                                     << X_PC_sim.matrix();
  EXPECT_EQ(fusion.camera.width, sim.stereo.width) << overlay;
  EXPECT_DOUBLE_EQ(fusion.camera.fx, sim.stereo.fx_px) << overlay;
  EXPECT_DOUBLE_EQ(fusion.camera.baseline_m, sim.stereo.baseline_m) << overlay;
}

TEST(FusionConfig, TheCameraIsWhereTheSimulatorPutsItInBothWalkingModes) {
  expect_same_camera("walking/multisense_lidar.yaml");
  expect_same_camera("walking/multisense_stereo.yaml");
}

TEST(FusionConfig, TheStereoOverlayPitchesTheCameraFurtherDown) {
  ff::FusionConfig lidar = ff::load_fusion_config(foothold::config_path("walking/fusion.yaml"));
  ff::FusionConfig stereo = lidar;
  ff::apply_sensor_config(foothold::config_path("walking/multisense_stereo.yaml"), &stereo);
  // The optical axis (camera z) in the pelvis frame, its angle below the horizontal.
  const auto depression_deg = [](const ff::FusionConfig& c) {
    return std::asin(-(c.X_PH * c.X_HC).linear().col(2).z()) * 180.0 / M_PI;
  };
  EXPECT_NEAR(depression_deg(lidar), 40.0, 1e-6);
  EXPECT_NEAR(depression_deg(stereo), 65.0, 1e-6);
  EXPECT_THROW(ff::apply_sensor_config("/nonexistent/multisense.yaml", &stereo), foothold::ConfigError);
}

}  // namespace

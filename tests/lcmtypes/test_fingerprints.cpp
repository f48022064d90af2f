// The 34 compatibility types must keep the original stack's fingerprints. The expected values
// are computed here, independently of lcm-gen and of lcmtypes/*.lcm, from the layouts of
// ../shared/INTERFACES.md transcribed below, with LCM's fingerprint algorithm:
//   base(struct) = fold over members of: name, primitive type name (compound members are
//                  hashed through their own type instead), number of dimensions, and per
//                  dimension its mode (0 constant, 1 variable) and size text;
//   hash(struct) = rotl1(base + sum over compound members of hash(member type)).
#include <gtest/gtest.h>

#include <bot_core/force_torque_t.hpp>
#include <bot_core/image_metadata_t.hpp>
#include <bot_core/image_t.hpp>
#include <bot_core/images_t.hpp>
#include <bot_core/joint_state_t.hpp>
#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pointcloud_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/position_3d_t.hpp>
#include <bot_core/quaternion_t.hpp>
#include <bot_core/rigid_transform_t.hpp>
#include <bot_core/robot_state_t.hpp>
#include <bot_core/twist_t.hpp>
#include <bot_core/vector_3d_t.hpp>
#include <bot_procman/command2_t.hpp>
#include <bot_procman/deputy_cmd2_t.hpp>
#include <bot_procman/discovery_t.hpp>
#include <bot_procman/info2_t.hpp>
#include <bot_procman/orders2_t.hpp>
#include <bot_procman/printf_t.hpp>
#include <bot_procman/sheriff_cmd2_t.hpp>
#include <drc/controller_status_t.hpp>
#include <drc/foot_contact_estimate_t.hpp>
#include <drc/footstep_params_t.hpp>
#include <drc/footstep_plan_params_t.hpp>
#include <drc/footstep_plan_progress_t.hpp>
#include <drc/footstep_plan_request_t.hpp>
#include <drc/footstep_plan_t.hpp>
#include <drc/footstep_t.hpp>
#include <drc/iris_region_t.hpp>
#include <drc/lin_con_t.hpp>
#include <drc/plan_control_t.hpp>
#include <drc/plan_status_t.hpp>
#include <multisense/command_t.hpp>

#include <cstdint>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

// INTERFACES.md layouts, in its notation: "name: type", "name[n]: type" (variable length),
// "name[3]: type" (fixed), "name[n][3]: type". Types: the project's short names
// (int64, float, ...) or package-qualified structs.
std::map<std::string, std::vector<std::string>> g_layouts = {
    {"bot_core.planar_lidar_t",
     {"utime: int64", "nranges: int32", "ranges[nranges]: float", "nintensities: int32",
      "intensities[nintensities]: float", "rad0: float", "radstep: float"}},
    {"bot_core.pose_t",
     {"utime: int64", "pos[3]: double", "vel[3]: double", "orientation[4]: double",
      "rotation_rate[3]: double", "accel[3]: double"}},
    {"bot_core.image_metadata_t", {"key: string", "n: int32", "value[n]: byte"}},
    {"bot_core.image_t",
     {"utime: int64", "width: int32", "height: int32", "row_stride: int32", "pixelformat: int32",
      "size: int32", "data[size]: byte", "nmetadata: int32",
      "metadata[nmetadata]: bot_core.image_metadata_t"}},
    {"bot_core.images_t",
     {"utime: int64", "n_images: int32", "image_types[n_images]: int16",
      "images[n_images]: bot_core.image_t"}},
    {"bot_core.rigid_transform_t", {"utime: int64", "trans[3]: double", "quat[4]: double"}},
    {"bot_core.vector_3d_t", {"x: double", "y: double", "z: double"}},
    {"bot_core.quaternion_t", {"w: double", "x: double", "y: double", "z: double"}},
    {"bot_core.position_3d_t",
     {"translation: bot_core.vector_3d_t", "rotation: bot_core.quaternion_t"}},
    {"bot_core.twist_t",
     {"linear_velocity: bot_core.vector_3d_t", "angular_velocity: bot_core.vector_3d_t"}},
    {"bot_core.force_torque_t",
     {"l_foot_force_z: float", "l_foot_torque_x: float", "l_foot_torque_y: float",
      "r_foot_force_z: float", "r_foot_torque_x: float", "r_foot_torque_y: float",
      "l_hand_force[3]: float", "l_hand_torque[3]: float", "r_hand_force[3]: float",
      "r_hand_torque[3]: float"}},
    {"bot_core.robot_state_t",
     {"utime: int64", "pose: bot_core.position_3d_t", "twist: bot_core.twist_t",
      "num_joints: int16", "joint_name[num_joints]: string", "joint_position[num_joints]: float",
      "joint_velocity[num_joints]: float", "joint_effort[num_joints]: float",
      "force_torque: bot_core.force_torque_t"}},
    {"bot_core.joint_state_t",
     {"utime: int64", "num_joints: int16", "joint_name[num_joints]: string",
      "joint_position[num_joints]: float", "joint_velocity[num_joints]: float",
      "joint_effort[num_joints]: float"}},
    {"bot_core.pointcloud_t",
     {"utime: int64", "seq: int32", "frame_id: string", "n_points: int32",
      "points[n_points][3]: float", "n_channels: int32", "channel_names[n_channels]: string",
      "channels[n_channels][n_points]: float"}},
    {"multisense.command_t",
     {"utime: int64", "fps: float", "gain: float", "exposure_us: int32", "rpm: float",
      "agc: int8", "leds_flash: boolean", "leds_duty_cycle: float"}},
    {"drc.footstep_params_t",
     {"utime: int64", "step_speed: float", "drake_min_hold_time: float", "step_height: float",
      "constrain_full_foot_pose: boolean", "bdi_step_duration: float",
      "bdi_sway_duration: float", "bdi_lift_height: float", "bdi_toe_off: int32",
      "bdi_knee_nominal: float", "bdi_max_body_accel: float", "bdi_max_foot_vel: float",
      "bdi_sway_end_dist: float", "bdi_step_end_dist: float", "mu: float",
      "drake_instep_shift: float", "support_contact_groups: int8",
      "prevent_swing_undershoot: boolean", "prevent_swing_overshoot: boolean"}},
    {"drc.footstep_t",
     {"utime: int64", "pos: bot_core.position_3d_t", "id: int32", "is_right_foot: boolean",
      "is_in_contact: boolean", "fixed_x: boolean", "fixed_y: boolean", "fixed_z: boolean",
      "fixed_roll: boolean", "fixed_pitch: boolean", "fixed_yaw: boolean",
      "num_terrain_pts: int32", "terrain_path_dist[num_terrain_pts]: float",
      "terrain_height[num_terrain_pts]: float", "infeasibility: double",
      "params: drc.footstep_params_t"}},
    {"drc.footstep_plan_params_t",
     {"utime: int64", "max_num_steps: int32", "min_num_steps: int32", "min_step_width: float",
      "nom_step_width: float", "max_step_width: float", "nom_forward_step: float",
      "max_forward_step: float", "nom_upward_step: float", "nom_downward_step: float",
      "planning_mode: int8", "behavior: int8", "map_mode: int8", "leading_foot: int8"}},
    {"drc.lin_con_t",
     {"utime: int64", "m: int32", "n: int32", "m_times_n: int32", "A[m_times_n]: double",
      "b[m]: double"}},
    {"drc.iris_region_t",
     {"utime: int64", "lin_con: drc.lin_con_t", "seed_pose: bot_core.position_3d_t"}},
    {"drc.footstep_plan_t",
     {"utime: int64", "num_steps: int32", "footsteps[num_steps]: drc.footstep_t",
      "num_iris_regions: int32", "iris_regions[num_iris_regions]: drc.iris_region_t",
      "iris_region_assignments[num_steps]: int32", "params: drc.footstep_plan_params_t"}},
    {"drc.footstep_plan_request_t",
     {"utime: int64", "initial_state: bot_core.robot_state_t",
      "goal_pos: bot_core.position_3d_t", "num_goal_steps: int32",
      "goal_steps[num_goal_steps]: drc.footstep_t", "num_existing_steps: int32",
      "existing_steps[num_existing_steps]: drc.footstep_t", "num_iris_regions: int32",
      "iris_regions[num_iris_regions]: drc.iris_region_t", "params: drc.footstep_plan_params_t",
      "default_step_params: drc.footstep_params_t"}},
    {"drc.footstep_plan_progress_t", {"utime: int64", "num_steps: int32", "current_step: int32"}},
    {"drc.foot_contact_estimate_t",
     {"utime: int64", "detection_method: int8", "left_contact: float", "right_contact: float"}},
    {"drc.controller_status_t",
     {"utime: int64", "state: int8", "controller_utime: int64", "V: float", "Vdot: float"}},
    {"drc.plan_status_t",
     {"utime: int64", "execution_status: int8", "last_plan_msg_utime: int64",
      "last_plan_start_utime: int64", "plan_type: int8", "recovery_enabled: boolean",
      "bracing_enabled: boolean"}},
    {"drc.plan_control_t", {"utime: int64", "control: int16"}},
    {"bot_procman.command2_t",
     {"exec_str: string", "command_name: string", "group: string", "auto_respawn: boolean",
      "stop_signal: int8", "stop_time_allowed: float", "num_options: int32",
      "option_names[num_options]: string", "option_values[num_options]: string"}},
    {"bot_procman.sheriff_cmd2_t",
     {"cmd: bot_procman.command2_t", "desired_runid: int32", "force_quit: int8",
      "sheriff_id: int32"}},
    {"bot_procman.orders2_t",
     {"utime: int64", "host: string", "sheriff_name: string", "ncmds: int32",
      "cmds[ncmds]: bot_procman.sheriff_cmd2_t", "num_options: int32",
      "option_names[num_options]: string", "option_values[num_options]: string"}},
    {"bot_procman.deputy_cmd2_t",
     {"cmd: bot_procman.command2_t", "pid: int32", "actual_runid: int32", "exit_code: int32",
      "cpu_usage: float", "mem_vsize_bytes: int64", "mem_rss_bytes: int64",
      "sheriff_id: int32"}},
    {"bot_procman.info2_t",
     {"utime: int64", "host: string", "cpu_load: float", "phys_mem_total_bytes: int64",
      "phys_mem_free_bytes: int64", "swap_total_bytes: int64", "swap_free_bytes: int64",
      "ncmds: int32", "cmds[ncmds]: bot_procman.deputy_cmd2_t", "num_options: int32",
      "option_names[num_options]: string", "option_values[num_options]: string"}},
    {"bot_procman.printf_t",
     {"utime: int64", "deputy_name: string", "sheriff_id: int32", "text: string"}},
    {"bot_procman.discovery_t", {"utime: int64", "host: string", "nonce: int64"}},
};

// The LCM spelling of the primitive types used in the notation above.
const std::map<std::string, std::string> kPrimitives = {
    {"int8", "int8_t"},   {"int16", "int16_t"}, {"int32", "int32_t"}, {"int64", "int64_t"},
    {"float", "float"},   {"double", "double"}, {"string", "string"}, {"boolean", "boolean"},
    {"byte", "byte"}};

struct Member {
  std::string name;
  std::string type;
  std::vector<std::string> dims;  // sizes as written
};

Member parse_member(const std::string& text) {
  Member m;
  const auto colon = text.find(':');
  std::string declarator = text.substr(0, colon);
  m.type = text.substr(colon + 2);
  const auto bracket = declarator.find('[');
  m.name = declarator.substr(0, bracket);
  for (auto pos = bracket; pos != std::string::npos; pos = declarator.find('[', pos + 1)) {
    m.dims.push_back(declarator.substr(pos + 1, declarator.find(']', pos) - pos - 1));
  }
  return m;
}

int64_t update(int64_t v, char c) {
  // Arithmetic shift of a signed value, as LCM's generator does (gcc semantics).
  return ((v << 8) ^ (v >> 55)) + c;
}

int64_t update_string(int64_t v, const std::string& s) {
  v = update(v, static_cast<char>(s.size()));
  for (char c : s) v = update(v, c);
  return v;
}

bool is_number(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

uint64_t expected_hash(const std::string& type, std::set<std::string> parents = {}) {
  if (parents.count(type)) return 0;
  parents.insert(type);
  int64_t v = 0x12345678;
  uint64_t children = 0;
  for (const std::string& text : g_layouts.at(type)) {
    const Member m = parse_member(text);
    v = update_string(v, m.name);
    const auto primitive = kPrimitives.find(m.type);
    if (primitive != kPrimitives.end()) {
      v = update_string(v, primitive->second);
    } else {
      children += expected_hash(m.type, parents);
    }
    v = update(v, static_cast<char>(m.dims.size()));
    for (const std::string& dim : m.dims) {
      v = update(v, static_cast<char>(is_number(dim) ? 0 : 1));
      v = update_string(v, dim);
    }
  }
  const uint64_t hash = static_cast<uint64_t>(v) + children;
  return (hash << 1) + ((hash >> 63) & 1);
}

template <class Msg>
uint64_t generated_hash() {
  return static_cast<uint64_t>(Msg::getHash());
}

const std::map<std::string, uint64_t (*)()> kGenerated = {
    {"bot_core.planar_lidar_t", generated_hash<bot_core::planar_lidar_t>},
    {"bot_core.pose_t", generated_hash<bot_core::pose_t>},
    {"bot_core.image_metadata_t", generated_hash<bot_core::image_metadata_t>},
    {"bot_core.image_t", generated_hash<bot_core::image_t>},
    {"bot_core.images_t", generated_hash<bot_core::images_t>},
    {"bot_core.rigid_transform_t", generated_hash<bot_core::rigid_transform_t>},
    {"bot_core.vector_3d_t", generated_hash<bot_core::vector_3d_t>},
    {"bot_core.quaternion_t", generated_hash<bot_core::quaternion_t>},
    {"bot_core.position_3d_t", generated_hash<bot_core::position_3d_t>},
    {"bot_core.twist_t", generated_hash<bot_core::twist_t>},
    {"bot_core.force_torque_t", generated_hash<bot_core::force_torque_t>},
    {"bot_core.robot_state_t", generated_hash<bot_core::robot_state_t>},
    {"bot_core.joint_state_t", generated_hash<bot_core::joint_state_t>},
    {"bot_core.pointcloud_t", generated_hash<bot_core::pointcloud_t>},
    {"multisense.command_t", generated_hash<multisense::command_t>},
    {"drc.footstep_params_t", generated_hash<drc::footstep_params_t>},
    {"drc.footstep_t", generated_hash<drc::footstep_t>},
    {"drc.footstep_plan_params_t", generated_hash<drc::footstep_plan_params_t>},
    {"drc.lin_con_t", generated_hash<drc::lin_con_t>},
    {"drc.iris_region_t", generated_hash<drc::iris_region_t>},
    {"drc.footstep_plan_t", generated_hash<drc::footstep_plan_t>},
    {"drc.footstep_plan_request_t", generated_hash<drc::footstep_plan_request_t>},
    {"drc.footstep_plan_progress_t", generated_hash<drc::footstep_plan_progress_t>},
    {"drc.foot_contact_estimate_t", generated_hash<drc::foot_contact_estimate_t>},
    {"drc.controller_status_t", generated_hash<drc::controller_status_t>},
    {"drc.plan_status_t", generated_hash<drc::plan_status_t>},
    {"drc.plan_control_t", generated_hash<drc::plan_control_t>},
    {"bot_procman.command2_t", generated_hash<bot_procman::command2_t>},
    {"bot_procman.sheriff_cmd2_t", generated_hash<bot_procman::sheriff_cmd2_t>},
    {"bot_procman.orders2_t", generated_hash<bot_procman::orders2_t>},
    {"bot_procman.deputy_cmd2_t", generated_hash<bot_procman::deputy_cmd2_t>},
    {"bot_procman.info2_t", generated_hash<bot_procman::info2_t>},
    {"bot_procman.printf_t", generated_hash<bot_procman::printf_t>},
    {"bot_procman.discovery_t", generated_hash<bot_procman::discovery_t>},
};

TEST(Fingerprints, AllThirtyFourCompatibilityTypesAreCovered) {
  EXPECT_EQ(g_layouts.size(), 34u);
  EXPECT_EQ(kGenerated.size(), g_layouts.size());
}

TEST(Fingerprints, GeneratedTypesMatchTheOriginalLayouts) {
  for (const auto& [type, generated] : kGenerated) {
    std::ostringstream expected_hex, got_hex;
    expected_hex << std::hex << expected_hash(type);
    got_hex << std::hex << generated();
    EXPECT_EQ(got_hex.str(), expected_hex.str()) << type << " differs from INTERFACES.md";
  }
}

TEST(Fingerprints, ChangingAFieldChangesTheHash) {
  // The check above can only catch a wrong .lcm file if the algorithm is sensitive to each
  // input it hashes: names, primitive types and dimensions.
  const std::string type = "bot_core.rigid_transform_t";
  const uint64_t original = expected_hash(type);
  auto& layout = g_layouts.at(type);
  const std::vector<std::string> saved = layout;
  for (const std::vector<std::string>& variant :
       {std::vector<std::string>{"utime: int64", "trans[3]: double", "quat[4]: float"},
        std::vector<std::string>{"utime: int64", "trans[3]: double", "quaternion[4]: double"},
        std::vector<std::string>{"utime: int64", "trans[n]: double", "quat[4]: double"},
        std::vector<std::string>{"utime: int64", "quat[4]: double", "trans[3]: double"}}) {
    layout = variant;
    EXPECT_NE(expected_hash(type), original);
  }
  layout = saved;
  EXPECT_EQ(expected_hash(type), original);
}

}  // namespace

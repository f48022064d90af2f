// atlas-sim: the simulated Atlas behind the robot-level step interface, in real time.
//   in:  ATLAS_STEP_COMMAND (foothold.atlas_step_command_t), ATLAS_BEHAVIOR_COMMAND
//   out: ATLAS_STATE, ATLAS_STEP_FEEDBACK (at rate_hz and once per event), ATLAS_BEHAVIOR_STATE
//        (10 Hz and on every change)
#include <foothold/atlas_behavior_command_t.hpp>
#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/atlas_robot_state_t.hpp>
#include <foothold/atlas_step_command_t.hpp>
#include <foothold/atlas_step_feedback_t.hpp>

#include <chrono>
#include <exception>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "foothold/atlas_sim/step_file.hpp"
#include "foothold/atlas_sim/stepping_sim.hpp"
#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/terrain_course.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"

namespace {

using namespace foothold;
using namespace foothold::atlas_sim;

const char* kUsage =
    "usage: atlas-sim --terrain COURSE.yaml [--config atlas_sim.yaml]\n"
    "         Simulates Atlas's stepping controller on the course in real time over LCM.\n"
    "       atlas-sim --terrain COURSE.yaml --steps plan.json [--output result.json]\n"
    "         One shot: walks the steps (footstep-planner's plan.json layout) from the course's\n"
    "         start, faster than real time, and writes where each foot landed and any fall.\n";

int one_shot(const terrain::World& world, const SimOptions& options, const std::string& steps_path,
             const std::optional<std::string>& output_path) {
  std::ifstream in(steps_path);
  if (!in) {
    log::error(steps_path, ": cannot read");
    return 1;
  }
  std::stringstream text;
  text << in.rdbuf();
  const WalkResult result = walk(world, options, parse_steps_json(text.str(), steps_path));
  const std::string json = walk_result_json(result, world.course().name);
  if (output_path) {
    std::ofstream out(*output_path);
    out << json;
    if (!out) {
      log::error(*output_path, ": cannot write");
      return 1;
    }
  } else {
    std::cout << json;
  }
  log::info(result.completed_steps, " steps completed in ", result.duration_s, " s",
            result.behavior.fall_count > 0 ? "; fell: " + result.behavior.fall_detail : std::string());
  return 0;
}


class SimNode {
 public:
  SimNode(const terrain::World& world, const SimOptions& options, double rate_hz)
      : sim_(world, options), rate_hz_(rate_hz), start_utime_(now_utime()) {
    node_.subscribe<foothold::atlas_step_command_t>(
        "ATLAS_STEP_COMMAND",
        [this](const foothold::atlas_step_command_t& msg, const Received&) { on_step_command(msg); });
    node_.subscribe<foothold::atlas_behavior_command_t>(
        "ATLAS_BEHAVIOR_COMMAND",
        [this](const foothold::atlas_behavior_command_t& msg, const Received&) {
          on_behavior_command(msg);
        });
    node_.every(1.0 / rate_hz_, [this] { on_tick(); });
    node_.every(0.1, [this] { publish_behavior(); });
  }

  int run() {
    last_tick_ = std::chrono::steady_clock::now();
    publish_state();
    publish_feedback(foothold::atlas_step_feedback_t::EVENT_NONE, -1);
    publish_behavior();
    return node_.run();
  }

 private:
  void on_step_command(const foothold::atlas_step_command_t& msg) {
    require_count(msg.n_steps, 10000, "n_steps");
    require_size(msg.steps.size(), static_cast<std::size_t>(msg.n_steps), "steps");
    advance();
    std::vector<StepTarget> steps;
    steps.reserve(msg.steps.size());
    for (const foothold::atlas_step_t& s : msg.steps) {
      StepTarget t;
      t.index = s.index;
      t.foot = s.is_right_foot ? Foot::kRight : Foot::kLeft;
      t.X_WF = to_isometry_as_sent(s.pose);
      t.swing_height_m = s.swing_height_m;
      t.swing_s = s.step_duration_s;
      t.transfer_s = s.transfer_duration_s;
      steps.push_back(t);
    }
    std::string why;
    if (sim_.submit(msg.command_id, steps, &why)) {
      log::info("ATLAS_STEP_COMMAND: accepted command ", msg.command_id, " with ", steps.size(),
                " steps");
    } else {
      log::warn("ATLAS_STEP_COMMAND: rejected command ", msg.command_id, ": ", why);
    }
    publish_events();
  }

  void on_behavior_command(const foothold::atlas_behavior_command_t& msg) {
    advance();
    switch (msg.behavior) {
      case foothold::atlas_behavior_command_t::BEHAVIOR_STAND: sim_.request(BehaviorRequest::kStand); break;
      case foothold::atlas_behavior_command_t::BEHAVIOR_STEP: sim_.request(BehaviorRequest::kStep); break;
      case foothold::atlas_behavior_command_t::BEHAVIOR_STOP: sim_.request(BehaviorRequest::kStop); break;
      case foothold::atlas_behavior_command_t::BEHAVIOR_RESET: sim_.request(BehaviorRequest::kReset); break;
      default:
        throw InvalidInput("behavior " + std::to_string(msg.behavior) + " is not a BEHAVIOR_* value");
    }
    log::info("ATLAS_BEHAVIOR_COMMAND: behaviour ", static_cast<int>(msg.behavior));
    publish_events();
    publish_behavior();
  }

  void on_tick() {
    advance();
    publish_events();
    publish_state();
    publish_feedback(foothold::atlas_step_feedback_t::EVENT_NONE, -1);
  }

  // Brings the simulation up to the wall clock.
  void advance() {
    const auto now = std::chrono::steady_clock::now();
    const double dt_s = std::chrono::duration<double>(now - last_tick_).count();
    last_tick_ = now;
    sim_.step(std::max(0.0, dt_s));
  }

  int64_t utime() const { return start_utime_ + s_to_utime(sim_.time_s()); }

  void publish_events() {
    bool behavior_changed = false;
    for (const StepEvent& e : sim_.take_events()) {
      switch (e.type) {
        case StepEvent::Type::kLiftoff:
          publish_feedback(foothold::atlas_step_feedback_t::EVENT_LIFTOFF, e.step_index);
          break;
        case StepEvent::Type::kTouchdown:
          publish_feedback(foothold::atlas_step_feedback_t::EVENT_TOUCHDOWN, e.step_index);
          break;
        case StepEvent::Type::kCommandRejected:
          publish_feedback(foothold::atlas_step_feedback_t::EVENT_COMMAND_REJECTED, e.step_index);
          break;
        case StepEvent::Type::kFall:
          log::warn("FALL: ", e.detail);
          behavior_changed = true;
          break;
      }
    }
    if (behavior_changed) publish_behavior();
  }

  void publish_feedback(int8_t event, int event_step_index) {
    const Feedback& f = sim_.feedback();
    foothold::atlas_step_feedback_t msg{};
    msg.utime = utime();
    msg.command_id = f.command_id;
    msg.current_step_index = f.current_step_index;
    msg.next_step_index_needed = f.next_step_index_needed;
    msg.last_completed_index = f.last_completed_index;
    msg.step_phase = static_cast<int8_t>(f.phase);
    msg.event = event;
    msg.event_step_index = event_step_index;
    msg.n_queued = f.n_queued;
    node_.publish("ATLAS_STEP_FEEDBACK", msg);
  }

  void publish_state() {
    const RobotState s = sim_.state();
    foothold::atlas_robot_state_t msg{};
    msg.utime = utime();
    msg.pelvis = to_position_3d(s.X_WP);
    msg.pelvis_twist.linear_velocity.x = s.v_WP.x();
    msg.pelvis_twist.linear_velocity.y = s.v_WP.y();
    msg.pelvis_twist.linear_velocity.z = s.v_WP.z();
    msg.pelvis_twist.angular_velocity.x = s.w_WP.x();
    msg.pelvis_twist.angular_velocity.y = s.w_WP.y();
    msg.pelvis_twist.angular_velocity.z = s.w_WP.z();
    msg.left_foot = to_position_3d(s.X_WL);
    msg.right_foot = to_position_3d(s.X_WR);
    msg.left_contact = s.left_contact;
    msg.right_contact = s.right_contact;
    msg.num_joints = 0;
    node_.publish("ATLAS_STATE", msg);
  }

  void publish_behavior() {
    const BehaviorState& b = sim_.behavior();
    foothold::atlas_behavior_state_t msg{};
    msg.utime = utime();
    msg.behavior = static_cast<int8_t>(b.behavior);
    msg.fall_count = b.fall_count;
    msg.fall_reason = b.fall_detail;
    msg.fall_code = static_cast<int8_t>(b.fall_reason);
    node_.publish("ATLAS_BEHAVIOR_STATE", msg);
  }

  LcmNode node_;
  SteppingSim sim_;
  double rate_hz_;
  int64_t start_utime_;
  std::chrono::steady_clock::time_point last_tick_;
};

}  // namespace

int main(int argc, char** argv) {
  log::set_program_name("atlas-sim");
  const Args args = Args::parse_or_exit(argc, argv, {"--terrain", "--config", "--steps", "--output"}, {}, kUsage);
  try {
    if (!args.has("--terrain")) {
      std::cerr << "atlas-sim: --terrain is required\n" << kUsage;
      return 2;
    }
    const Config config = Config::load(args.get("--config", config_path("atlas_sim.yaml")));
    const SimOptions options = load_sim_options(config);
    const double rate_hz = config.get<double>("rate_hz", 200.0);
    if (!(rate_hz >= 100.0 && rate_hz <= 2000.0)) config.fail("rate_hz", "must be in [100, 2000]");
    const terrain::World world(terrain::load_course(*args.get("--terrain")));
    if (args.has("--steps")) return one_shot(world, options, *args.get("--steps"), args.get("--output"));
    SimNode node(world, options, rate_hz);
    log::info("standing on '", world.course().name, "' (", world.course().source, ")");
    return node.run();
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}

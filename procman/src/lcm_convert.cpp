#include "foothold/procman/lcm_convert.hpp"

#include <cmath>

#include "foothold/common/validate.hpp"

namespace foothold::procman {

bot_procman::command2_t to_lcm(const CommandSpec& spec) {
  bot_procman::command2_t c;
  c.exec_str = spec.exec_str;
  c.command_name = spec.name;
  c.group = spec.group;
  c.auto_respawn = spec.auto_respawn;
  c.stop_signal = static_cast<int8_t>(spec.stop_signal);
  c.stop_time_allowed = static_cast<float>(spec.stop_time_allowed_s);
  c.num_options = 0;
  return c;
}

CommandSpec from_lcm(const bot_procman::command2_t& c) {
  require(c.stop_signal >= 0 && c.stop_signal <= 64,
          "cmd \"" + c.command_name + "\": stop_signal " + std::to_string(c.stop_signal) + " is not a signal");
  require(std::isfinite(c.stop_time_allowed) && c.stop_time_allowed >= 0,
          "cmd \"" + c.command_name + "\": stop_time_allowed is negative or not finite");
  require_size(c.option_names.size(), static_cast<std::size_t>(c.num_options), "option_names");
  require_size(c.option_values.size(), static_cast<std::size_t>(c.num_options), "option_values");
  CommandSpec spec;
  spec.exec_str = c.exec_str;
  spec.name = c.command_name;
  spec.group = c.group;
  spec.auto_respawn = c.auto_respawn;
  // The original sheriff leaves 0 for "default": SIGINT.
  spec.stop_signal = c.stop_signal == 0 ? 2 : c.stop_signal;
  spec.stop_time_allowed_s = c.stop_time_allowed;
  return spec;
}

std::vector<Order> orders_from_lcm(const bot_procman::orders2_t& msg) {
  require_size(msg.cmds.size(), static_cast<std::size_t>(msg.ncmds), "cmds");
  std::vector<Order> out;
  for (const bot_procman::sheriff_cmd2_t& c : msg.cmds) {
    Order o;
    o.sheriff_id = c.sheriff_id;
    o.spec = from_lcm(c.cmd);
    o.desired_runid = c.desired_runid;
    o.force_quit = c.force_quit != 0;
    out.push_back(std::move(o));
  }
  return out;
}

bot_procman::orders2_t orders_to_lcm(const std::string& host, const std::string& sheriff_name,
                                     const std::vector<Order>& orders, int64_t utime) {
  bot_procman::orders2_t msg;
  msg.utime = utime;
  msg.host = host;
  msg.sheriff_name = sheriff_name;
  for (const Order& o : orders) {
    bot_procman::sheriff_cmd2_t c;
    c.cmd = to_lcm(o.spec);
    c.desired_runid = o.desired_runid;
    c.force_quit = o.force_quit ? 1 : 0;
    c.sheriff_id = o.sheriff_id;
    msg.cmds.push_back(std::move(c));
  }
  msg.ncmds = static_cast<int32_t>(msg.cmds.size());
  msg.num_options = 0;
  return msg;
}

bot_procman::info2_t info_to_lcm(const std::string& host, const HostReport& report, int64_t utime) {
  bot_procman::info2_t msg;
  msg.utime = utime;
  msg.host = host;
  msg.cpu_load = static_cast<float>(report.cpu_load);
  msg.phys_mem_total_bytes = report.memory.total_bytes;
  msg.phys_mem_free_bytes = report.memory.free_bytes;
  msg.swap_total_bytes = report.memory.swap_total_bytes;
  msg.swap_free_bytes = report.memory.swap_free_bytes;
  for (const CommandReport& r : report.commands) {
    bot_procman::deputy_cmd2_t c;
    c.cmd = to_lcm(r.spec);
    c.pid = r.pid;
    c.actual_runid = r.actual_runid;
    c.exit_code = r.exit_code;
    c.cpu_usage = r.cpu_usage;
    c.mem_vsize_bytes = r.mem_vsize_bytes;
    c.mem_rss_bytes = r.mem_rss_bytes;
    c.sheriff_id = r.sheriff_id;
    msg.cmds.push_back(std::move(c));
  }
  msg.ncmds = static_cast<int32_t>(msg.cmds.size());
  msg.num_options = 0;
  return msg;
}

DeputyReport info_from_lcm(const bot_procman::info2_t& msg) {
  require_size(msg.cmds.size(), static_cast<std::size_t>(msg.ncmds), "cmds");
  require(!msg.host.empty(), "host is empty");
  DeputyReport out;
  out.host = msg.host;
  out.host_report.cpu_load = msg.cpu_load;
  out.host_report.memory.total_bytes = msg.phys_mem_total_bytes;
  out.host_report.memory.free_bytes = msg.phys_mem_free_bytes;
  out.host_report.memory.swap_total_bytes = msg.swap_total_bytes;
  out.host_report.memory.swap_free_bytes = msg.swap_free_bytes;
  for (const bot_procman::deputy_cmd2_t& c : msg.cmds) {
    CommandReport r;
    r.sheriff_id = c.sheriff_id;
    r.spec = from_lcm(c.cmd);
    r.pid = c.pid;
    r.actual_runid = c.actual_runid;
    r.exit_code = c.exit_code;
    r.cpu_usage = c.cpu_usage;
    r.mem_vsize_bytes = c.mem_vsize_bytes;
    r.mem_rss_bytes = c.mem_rss_bytes;
    out.host_report.commands.push_back(std::move(r));
  }
  return out;
}

}  // namespace foothold::procman

// The wire types and back: every field survives, and what the decoder cannot check is checked.
#include <gtest/gtest.h>

#include <cmath>

#include "foothold/common/validate.hpp"
#include "foothold/procman/lcm_convert.hpp"

using namespace foothold::procman;

TEST(ProcmanLcmConvert, OrdersRoundTrip) {
  Order o;
  o.sheriff_id = 7;
  o.spec = {"FOO=1 ${FOOTHOLD_BIN}/fusion", "fusion", "base/perception", true, 15, 2.5};
  o.desired_runid = 3;
  o.force_quit = true;
  const bot_procman::orders2_t msg = orders_to_lcm("base", "sheriff@x", {o}, 123);
  EXPECT_EQ(msg.host, "base");
  EXPECT_EQ(msg.sheriff_name, "sheriff@x");
  EXPECT_EQ(msg.utime, 123);
  ASSERT_EQ(msg.ncmds, 1);
  // Through the encoder, as on the wire.
  std::vector<uint8_t> bytes(static_cast<std::size_t>(msg.getEncodedSize()));
  ASSERT_GT(msg.encode(bytes.data(), 0, static_cast<int>(bytes.size())), 0);
  bot_procman::orders2_t decoded;
  ASSERT_GT(decoded.decode(bytes.data(), 0, static_cast<int>(bytes.size())), 0);
  const std::vector<Order> back = orders_from_lcm(decoded);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].sheriff_id, 7);
  EXPECT_EQ(back[0].spec.exec_str, o.spec.exec_str);
  EXPECT_EQ(back[0].spec.name, "fusion");
  EXPECT_EQ(back[0].spec.group, "base/perception");
  EXPECT_TRUE(back[0].spec.auto_respawn);
  EXPECT_EQ(back[0].spec.stop_signal, 15);
  EXPECT_DOUBLE_EQ(back[0].spec.stop_time_allowed_s, 2.5);
  EXPECT_EQ(back[0].desired_runid, 3);
  EXPECT_TRUE(back[0].force_quit);
}

TEST(ProcmanLcmConvert, InfoRoundTrip) {
  HostReport r;
  r.cpu_load = 0.25;
  r.memory = {1 << 30, 1 << 29, 1 << 20, 1 << 19};
  CommandReport c;
  c.sheriff_id = 2;
  c.spec.name = "lidar-filter";
  c.pid = 4242;
  c.actual_runid = 5;
  c.exit_code = 256;
  c.cpu_usage = 0.5f;
  c.mem_vsize_bytes = 1 << 24;
  c.mem_rss_bytes = 1 << 22;
  r.commands = {c};
  const DeputyReport back = info_from_lcm(info_to_lcm("robot", r, 99));
  EXPECT_EQ(back.host, "robot");
  EXPECT_FLOAT_EQ(back.host_report.cpu_load, 0.25f);
  EXPECT_EQ(back.host_report.memory.total_bytes, 1 << 30);
  EXPECT_EQ(back.host_report.memory.swap_free_bytes, 1 << 19);
  ASSERT_EQ(back.host_report.commands.size(), 1u);
  const CommandReport& b = back.host_report.commands[0];
  EXPECT_EQ(b.sheriff_id, 2);
  EXPECT_EQ(b.spec.name, "lidar-filter");
  EXPECT_EQ(b.pid, 4242);
  EXPECT_EQ(b.actual_runid, 5);
  EXPECT_EQ(b.exit_code, 256);
  EXPECT_FLOAT_EQ(b.cpu_usage, 0.5f);
  EXPECT_EQ(b.mem_rss_bytes, 1 << 22);
}

TEST(ProcmanLcmConvert, RejectsWhatTheDecoderCannot) {
  Order o;
  o.spec.name = "x";
  bot_procman::orders2_t msg = orders_to_lcm("h", "s", {o}, 0);
  msg.cmds[0].cmd.stop_time_allowed = NAN;
  EXPECT_THROW(orders_from_lcm(msg), foothold::InvalidInput);
  msg.cmds[0].cmd.stop_time_allowed = 1;
  msg.cmds[0].cmd.stop_signal = 99;
  EXPECT_THROW(orders_from_lcm(msg), foothold::InvalidInput);
  msg.cmds[0].cmd.stop_signal = 0;  // the original sheriff's "default"
  EXPECT_EQ(orders_from_lcm(msg)[0].spec.stop_signal, 2);
  msg.ncmds = 2;
  EXPECT_THROW(orders_from_lcm(msg), foothold::InvalidInput);
  bot_procman::info2_t info = info_to_lcm("", HostReport{}, 0);
  EXPECT_THROW(info_from_lcm(info), foothold::InvalidInput);
}

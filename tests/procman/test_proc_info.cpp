// /proc readers on fixed text and on this very process.
#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/wait.h>

#include "foothold/procman/proc_info.hpp"

using namespace foothold::procman;

TEST(ProcmanProcInfo, ParsesStatWithAnAwkwardName) {
  // comm with spaces and a ')' in it; fields from proc(5).
  const std::string line =
      "4242 (my (odd) prog) S 1 4242 4240 34816 4242 4194560 100 0 0 0 "
      "250 50 0 0 20 0 3 0 12345 104857600 2560 18446744073709551615 1 1 0 0 0 0 0 0 0 0 0 0 17 1 0 0 0 0 0";
  const auto s = parse_process_stat(line, 4096);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->pid, 4242);
  EXPECT_EQ(s->state, 'S');
  EXPECT_EQ(s->ppid, 1);
  EXPECT_EQ(s->pgid, 4242);
  EXPECT_EQ(s->sid, 4240);
  EXPECT_EQ(s->cpu_ticks, 300u);
  EXPECT_EQ(s->vsize_bytes, 104857600u);
  EXPECT_EQ(s->rss_bytes, 2560u * 4096u);
  EXPECT_FALSE(parse_process_stat("4242 no parens", 4096));
  EXPECT_FALSE(parse_process_stat("4242 (short) S 1 2", 4096));
}

TEST(ProcmanProcInfo, ReadsItself) {
  const auto s = read_process_stat(getpid());
  ASSERT_TRUE(s);
  EXPECT_EQ(s->pid, getpid());
  EXPECT_EQ(s->ppid, getppid());
  EXPECT_EQ(s->sid, getsid(0));
  EXPECT_GT(s->rss_bytes, 0u);
  EXPECT_GT(s->vsize_bytes, s->rss_bytes);
}

TEST(ProcmanProcInfo, HostCpuAndMemory) {
  const auto t = parse_proc_stat("cpu  100 20 30 800 50 0 0 0 0 0\ncpu0 1 2 3 4\n");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->total, 1000u);
  EXPECT_EQ(t->busy, 150u);  // idle and iowait are not busy
  EXPECT_FALSE(parse_proc_stat("intr 1 2 3"));

  CpuLoadMeter meter;
  EXPECT_EQ(meter.update({150, 1000}), 0.0);
  EXPECT_DOUBLE_EQ(meter.update({250, 1400}), 0.25);

  const auto m = parse_meminfo("MemTotal:       16000 kB\nMemFree:   1000 kB\nMemAvailable:   8000 kB\n"
                               "SwapTotal: 2000 kB\nSwapFree: 500 kB\n");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->total_bytes, 16000 * 1024);
  EXPECT_EQ(m->free_bytes, 8000 * 1024);
  EXPECT_EQ(m->swap_total_bytes, 2000 * 1024);
  EXPECT_EQ(m->swap_free_bytes, 500 * 1024);
  EXPECT_FALSE(parse_meminfo("nothing: 1\n"));

  const auto live_cpu = read_host_cpu_times();
  const auto live_mem = read_host_memory();
  ASSERT_TRUE(live_cpu && live_mem);
  EXPECT_GT(live_cpu->total, live_cpu->busy);
  EXPECT_GT(live_mem->total_bytes, live_mem->free_bytes);
}

TEST(ProcmanProcInfo, CommandProcessesFollowSessionAndTree) {
  // A session (sid 10) with a leader, a child that stayed and a grandchild that moved to its
  // own session; an unrelated process; a zombie member.
  std::vector<ProcessStat> table;
  auto add = [&](pid_t pid, pid_t ppid, pid_t sid, char state = 'S') {
    ProcessStat s;
    s.pid = pid;
    s.ppid = ppid;
    s.sid = sid;
    s.pgid = sid;
    s.state = state;
    table.push_back(s);
  };
  add(10, 1, 10);
  add(11, 10, 10);
  add(12, 11, 12);   // setsid'd, still a descendant
  add(13, 1, 10);    // orphan of the session, reparented
  add(14, 10, 10, 'Z');
  add(20, 1, 20);
  auto pids = command_processes(table, 10);
  std::sort(pids.begin(), pids.end());
  EXPECT_EQ(pids, (std::vector<pid_t>{10, 11, 12, 13}));
  EXPECT_TRUE(command_processes(table, 99).empty());
}

TEST(ProcmanProcInfo, ReadAllSeesAChild) {
  const pid_t child = fork();
  if (child == 0) {
    pause();
    _exit(0);
  }
  bool found = false;
  for (const ProcessStat& s : read_all_process_stats()) found = found || (s.pid == child && s.ppid == getpid());
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  EXPECT_TRUE(found);
}

// procman-lossy-link IFACE_A IFACE_B LOSS [SEED]: a layer-2 link between two interfaces that
// drops each frame with probability LOSS (0..1), for the two-host procman test. It stands in
// for `tc qdisc ... netem loss`, which this kernel lacks: it forwards every Ethernet frame
// that arrives on one interface out of the other, so multicast with ttl=1 crosses it just
// as it crosses a switch. SIGUSR1 sets the loss to 0, SIGUSR2 back to LOSS; SIGTERM
// prints how many frames it forwarded and dropped, and exits.
#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

namespace {

std::atomic<int> g_mode{1};  // 0: lossless, 1: the configured loss
std::atomic<bool> g_stop{false};

int open_raw(const char* name) {
  const int fd = socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
  if (fd < 0) return -1;
  const unsigned index = if_nametoindex(name);
  if (index == 0) return -1;
  sockaddr_ll address{};
  address.sll_family = AF_PACKET;
  address.sll_protocol = htons(ETH_P_ALL);
  address.sll_ifindex = static_cast<int>(index);
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) return -1;
  packet_mreq promiscuous{};
  promiscuous.mr_ifindex = static_cast<int>(index);
  promiscuous.mr_type = PACKET_MR_PROMISC;
  setsockopt(fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &promiscuous, sizeof promiscuous);
  return fd;
}

// veth hands frames over with the UDP checksum left for the hardware to fill in
// (CHECKSUM_PARTIAL); re-sent through a packet socket they would arrive wrong and be
// dropped. IPv4 allows "no checksum" (0), which is what a forwarded datagram gets.
void clear_udp_checksum(unsigned char* frame, std::size_t size) {
  if (size < 14 + 20 || frame[12] != 0x08 || frame[13] != 0x00) return;
  const std::size_t ip_header = static_cast<std::size_t>(frame[14] & 0x0f) * 4;
  if (frame[14 + 9] != 17 || size < 14 + ip_header + 8) return;
  frame[14 + ip_header + 6] = 0;
  frame[14 + ip_header + 7] = 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: procman-lossy-link IFACE_A IFACE_B LOSS [SEED]\n");
    return 2;
  }
  const double loss = std::atof(argv[3]);
  std::mt19937 random(argc > 4 ? static_cast<unsigned>(std::atoi(argv[4])) : 1u);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  signal(SIGUSR1, [](int) { g_mode = 0; });
  signal(SIGUSR2, [](int) { g_mode = 1; });
  struct sigaction stop {};
  stop.sa_handler = [](int) { g_stop = true; };
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);
  int fds[2] = {open_raw(argv[1]), open_raw(argv[2])};
  if (fds[0] < 0 || fds[1] < 0) {
    std::fprintf(stderr, "procman-lossy-link: cannot open %s / %s: %s\n", argv[1], argv[2], std::strerror(errno));
    return 1;
  }
  unsigned long forwarded = 0, dropped = 0;
  unsigned char frame[65536];
  while (!g_stop) {
    pollfd p[2] = {{fds[0], POLLIN, 0}, {fds[1], POLLIN, 0}};
    if (poll(p, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return 1;
    }
    for (int side = 0; side < 2; ++side) {
      if (!(p[side].revents & POLLIN)) continue;
      sockaddr_ll from{};
      socklen_t from_size = sizeof from;
      const ssize_t n = recvfrom(fds[side], frame, sizeof frame, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from),
                                 &from_size);
      // Our own transmissions come back as PACKET_OUTGOING: forwarding them would loop.
      if (n <= 0 || from.sll_pkttype == PACKET_OUTGOING) continue;
      if (g_mode == 1 && uniform(random) < loss) {
        ++dropped;
        continue;
      }
      clear_udp_checksum(frame, static_cast<std::size_t>(n));
      if (send(fds[1 - side], frame, static_cast<std::size_t>(n), 0) == n) ++forwarded;
    }
  }
  std::fprintf(stderr, "procman-lossy-link: loss %.2f: %lu frames forwarded, %lu dropped\n", loss, forwarded, dropped);
  return 0;
}

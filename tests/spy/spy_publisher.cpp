// Publishes a foothold.planar_region_list_t on TERRAIN_REGIONS at 10 Hz for up to
// argv[1] seconds (default 30), for the lcm-spy test.
#include <foothold/planar_region_list_t.hpp>

#include <cstdlib>

#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"

int main(int argc, char** argv) {
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 30.0;
  foothold::LcmNode node;
  int64_t count = 0;
  node.every(0.1, [&] {
    foothold::planar_region_list_t list{};
    list.utime = foothold::now_utime();
    list.request_id = ++count;
    list.stance_frame.rotation.w = 1.0;
    list.n_regions = 0;
    node.publish("TERRAIN_REGIONS", list);
  });
  node.after(duration_s, [&] { node.stop(); });
  return node.run();
}

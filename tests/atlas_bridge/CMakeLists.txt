foothold_add_gtest(test_atlas_bridge SOURCES test_step_bridge.cpp LIBS foothold_atlas_bridge TIMEOUT 60)

# atlas-sim and atlas-bridge as processes in a private network namespace.
if(TARGET atlas-sim)
  foothold_add_gtest(test_atlas_bridge_with_sim SOURCES test_bridge_with_sim.cpp
    LIBS foothold_atlas_bridge foothold_common NETNS TIMEOUT 90)
  add_dependencies(test_atlas_bridge_with_sim atlas-sim atlas-bridge)
endif()

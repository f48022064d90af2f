foothold_add_gtest(test_task_executor
  SOURCES test_task_queue.cpp test_planning.cpp test_continuous_walking.cpp
  LIBS foothold_task_executor)
foothold_add_gtest(test_task_executor_processes SOURCES test_operator_processes.cpp
  LIBS foothold_common NETNS TIMEOUT 90)
add_dependencies(test_task_executor_processes task-executor)
if(TARGET task-panel)
  add_dependencies(test_task_executor_processes task-panel)
endif()
foothold_add_gtest(test_walking_chain SOURCES test_walk_processes.cpp
  LIBS foothold_common NETNS TIMEOUT 150)
foreach(service atlas-sim multisense-sim atlas-bridge lidar-filter terrain-segmentation footstep-planner task-executor)
  if(TARGET ${service})
    add_dependencies(test_walking_chain ${service})
  endif()
endforeach()
# Many processes and real-time deadlines: alone, like the demo walk.
set_tests_properties(test_walking_chain PROPERTIES RUN_SERIAL TRUE)

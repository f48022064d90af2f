foothold_add_gtest(test_task_executor
  SOURCES test_task_queue.cpp test_planning.cpp test_continuous_walking.cpp
  LIBS foothold_task_executor)
foothold_add_gtest(test_task_executor_processes SOURCES test_operator_processes.cpp
  LIBS foothold_common NETNS TIMEOUT 90)
add_dependencies(test_task_executor_processes task-executor)
if(TARGET task-panel)
  add_dependencies(test_task_executor_processes task-panel)
endif()

# task-executor: Director's task queue and continuous walking (thesis Algorithm 3).
add_library(foothold_task_executor
  src/task_queue.cpp
  src/tasks.cpp
  src/planning.cpp
  src/continuous_walking.cpp)
target_include_directories(foothold_task_executor PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(foothold_task_executor PUBLIC foothold_common)

add_executable(task-executor main.cpp lcm_stack.cpp)
target_link_libraries(task-executor PRIVATE foothold_task_executor)

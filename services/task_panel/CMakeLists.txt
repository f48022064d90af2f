# task-panel: the operator's terminal view of the task executor (Director's task panel).
add_executable(task-panel main.cpp)
target_link_libraries(task-panel PRIVATE foothold_common)

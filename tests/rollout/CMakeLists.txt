craft_add_test(test_closed_loop SOURCES test_closed_loop.cpp LABELS slow sim TIMEOUT 900 COST 65)
craft_add_test(test_rollout SOURCES test_success_chart.cpp test_rollout_summary.cpp
               test_perception_scores.cpp test_fault_injection.cpp LABELS unit)
craft_add_test(test_rollout_video SOURCES test_rollout_video.cpp LABELS unit)
target_link_libraries(test_rollout_video PRIVATE ${OpenCV_LIBS})
target_include_directories(test_rollout_video SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(test_rollout PRIVATE ${OpenCV_LIBS})
target_include_directories(test_rollout SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

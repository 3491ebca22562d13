target_sources(craft PRIVATE
  closed_loop.cpp
  rollout_timeline.cpp
  success_chart.cpp)

target_sources(craft PRIVATE
  closed_loop.cpp
  rollout_timeline.cpp
  rollout_video.cpp
  success_chart.cpp)

# Closed-loop rollouts of a bundle in the simulator, their timelines, videos and charts.
craft_module(rollout DEPENDS core domain recorder signals estimator runtime datasets sim viz
  PRIVATE_LIBS craft_opencv)

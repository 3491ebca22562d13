# The ACT/CACT policy wrapper over models/act: config, normalization, chunk queue, prefetch.
craft_module(policy DEPENDS core domain signals models estimator PRIVATE_LIBS craft_opencv)

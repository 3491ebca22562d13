# The affordance estimator at inference: its config, input, network loading and online filter.
craft_module(estimator DEPENDS core domain signals models)

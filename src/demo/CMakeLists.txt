# `craft demo`: the pipeline end to end on the simulator.
craft_module(demo DEPENDS core domain datasets train sim export viz rollout)

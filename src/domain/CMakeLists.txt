# The domain terms: the affordance, the skin's geometry, the Episode and a run folder's files.
craft_module(domain DEPENDS core)

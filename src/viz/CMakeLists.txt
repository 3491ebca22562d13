# Pictures: plots, and the transform's SA maps, scalograms and timelines.
craft_module(viz DEPENDS core domain signals PRIVATE_LIBS craft_opencv)

# `craft export`: a checksummed runtime bundle from trained run folders.
craft_module(export DEPENDS core domain models estimator policy runtime datasets train sim)

# `craft export`: a checksummed runtime bundle from trained run folders, for the robot the runs'
# data describes (never sim's: the layer check holds it below sim).
craft_module(export DEPENDS core domain signals models estimator policy runtime datasets)

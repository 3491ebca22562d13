# Episode files (HDF5) and the training samples built from them.
craft_module(datasets DEPENDS core domain signals models estimator policy PUBLIC_LIBS craft_hdf5)

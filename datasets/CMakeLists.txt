# Episode files (HDF5) and the training samples built from them.
craft_module(datasets DEPENDS core domain hdf5 recorder signals models estimator policy)

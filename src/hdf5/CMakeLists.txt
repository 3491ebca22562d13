# Checked RAII helpers over the HDF5 C API: the episode files' reading, writing and appending.
craft_module(hdf5 DEPENDS core PUBLIC_LIBS craft_libhdf5)

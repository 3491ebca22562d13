# craft_runtime, the robot library behind include/craft/runtime.h. A robot library: its public
# include directory is include/ alone and the layers it is built on link privately, so a
# robot's control process sees the one header, and nothing for training, datasets or HDF5.
craft_module(runtime ROBOT_LIBRARY DEPENDS core domain signals models estimator policy
  PRIVATE_LIBS OpenSSL::Crypto)

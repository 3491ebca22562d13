# The episode recorder behind include/craft/recorder.h: streams appended to an episode file while
# the robot runs. No training code; installed with the runtime (libcraft_recorder).
craft_module(recorder DEPENDS core domain hdf5)
find_package(Threads REQUIRED)
target_link_libraries(craft_recorder PUBLIC Threads::Threads)

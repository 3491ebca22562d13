# The mechanoreceptor transforms: Butterworth band-passes, the Morlet CWT, the SA KDE, and the
# streaming tactile transform over them.
craft_module(signals DEPENDS core domain PUBLIC_LIBS Eigen3::Eigen PRIVATE_LIBS PkgConfig::FFTW3F)

# relia_train: the libtorch trainer, the torch twin of the network and the
# windowed baseline. Built only when Torch is found (Debian: libtorch-dev).
relia_add_library(relia_train
  src/torch_network.cpp
  src/trainer.cpp
  src/windowed_network.cpp
)
target_link_libraries(relia_train PUBLIC relia_model relia_eval relia_replay ${TORCH_LIBRARIES})
# libtorch's headers are not -Wpedantic clean.
target_compile_options(relia_train PRIVATE -Wno-pedantic)
target_compile_definitions(relia_train PUBLIC RELIA_HAVE_TORCH=1)

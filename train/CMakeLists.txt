# relia_train: the libtorch trainer, the torch twin of the network and the
# windowed baseline. Built only when Torch is found (Debian: libtorch-dev).
# c10d's Gloo process group: headers from libgloo-dev (found at the top), code in libtorch_cpu.
relia_add_library(relia_train
  src/augmentation.cpp
  src/distributed.cpp
  src/initial_weights.cpp
  src/torch_network.cpp
  src/trainer.cpp
  src/windowed_network.cpp
)
target_link_libraries(relia_train PUBLIC relia_model relia_eval relia_replay ${TORCH_LIBRARIES})
# libtorch's headers are not -Wpedantic clean.
target_compile_options(relia_train PRIVATE -Wno-pedantic)
target_compile_definitions(relia_train PUBLIC RELIA_HAVE_TORCH=1)
set_source_files_properties(src/distributed.cpp PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO)

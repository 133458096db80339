# relia: the command-line tool (convert, dataset, replay, eval, train, watch,
# devices, record-device, play-device).
# What relia watch draws, in a library of its own so a test can draw it.
add_library(relia_watch_screen STATIC watch_screen.cpp skeleton_view.cpp)
target_include_directories(relia_watch_screen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relia_watch_screen PUBLIC relia_core relia_client)

add_executable(relia
  main.cpp
  calibrate_command.cpp
  convert_command.cpp
  devices_command.cpp
  eval_command.cpp
  replay_command.cpp
  watch_command.cpp
)
target_link_libraries(relia PRIVATE relia_watch_screen relia_data relia_eval relia_model relia_replay relia_drivers relia_client CLI11::CLI11)
if(TARGET relia_train)
  target_sources(relia PRIVATE train_command.cpp)
  target_link_libraries(relia PRIVATE relia_train)
  target_compile_options(relia PRIVATE -Wno-pedantic)
endif()
install(TARGETS relia RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Built beside reliad (build/daemon/), where the README's commands run both.
set_target_properties(relia PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/daemon)

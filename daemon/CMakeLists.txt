# relia: the command-line tool (convert, dataset, replay).
add_executable(relia
  cli/main.cpp
  cli/convert_command.cpp
  cli/replay_command.cpp
)
target_link_libraries(relia PRIVATE relia_replay CLI11::CLI11)
install(TARGETS relia RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

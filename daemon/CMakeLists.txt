# relia: the command-line tool (convert, dataset, replay).
add_executable(relia
  cli/main.cpp
  cli/convert_command.cpp
  cli/replay_command.cpp
)
target_link_libraries(relia PRIVATE relia_replay CLI11::CLI11)
if(TARGET relia_train)
  target_sources(relia PRIVATE cli/train_command.cpp)
  target_link_libraries(relia PRIVATE relia_train)
  target_compile_options(relia PRIVATE -Wno-pedantic)
endif()
install(TARGETS relia RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

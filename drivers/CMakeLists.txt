# relia_drivers: the device driver state
# machine and its transport seam, and the hardware drivers:
#   hid/  hidapi (hidraw): hydra/ (Razer Hydra), wintracker/ (WintrackerIII)
#   usb/  libusb: latus/ (Polhemus Liberty Latus)
#   can/  SocketCAN: tracker/ (the Relia CAN tracker protocol)
#   runtime/  the OpenXR runtime's headset and controllers, as Monado's and
#             WiVRn's solarxr driver writes them (SlimeVR bridge protobuf)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)

# The protocols and the device recording format: byte parsing without device
# libraries (the fuzz targets link only this).
relia_add_library(relia_protocols STATIC
  core/axes.cpp
  core/device_recording.cpp
  core/link.cpp
  core/sensor_cycle.cpp
  hid/hydra/hydra.cpp
  hid/wintracker/wintracker.cpp
  usb/latus/latus.cpp
  can/tracker/can_tracker.cpp
)
target_link_libraries(relia_protocols PUBLIC relia_core)
set_target_properties(relia_protocols PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The SlimeVR bridge messages the newer driver writes to SlimeVRInput.
find_package(Protobuf REQUIRED)
protobuf_generate_cpp(slimevr_bridge_sources slimevr_bridge_headers runtime/slimevr_bridge.proto)

add_library(relia_drivers
  core/placement.cpp
  core/device_driver.cpp
  core/permissions.cpp
  hid/hidapi_link.cpp
  usb/libusb_link.cpp
  can/can_link.cpp
  devices.cpp
  runtime/runtime_devices.cpp
  ${slimevr_bridge_sources}
)
target_link_libraries(relia_drivers PUBLIC relia_protocols relia_core PRIVATE PkgConfig::HIDAPI PkgConfig::LIBUSB protobuf::libprotobuf Threads::Threads)
target_include_directories(relia_drivers PRIVATE ${CMAKE_CURRENT_BINARY_DIR})  # slimevr_bridge.pb.h

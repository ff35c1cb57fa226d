# saccade_usb: finds the USB device behind a V4L2 node through sysfs and resets it with libusb.
add_library(saccade_usb STATIC usb_reset.cpp)
target_include_directories(saccade_usb PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_usb PRIVATE PkgConfig::LIBUSB)
saccade_warnings(saccade_usb)

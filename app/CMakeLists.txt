# facecap-cli links the core alone (no Qt).
add_executable(facecap-cli cli_main.cpp cli_commands.cpp cli_demo.cpp cli_synth.cpp cli_interchange.cpp cli_gltf.cpp
  cli_stream.cpp cli_record.cpp)
# OpenCV draws the demo's pictures (cli_demo.cpp).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_include_directories(facecap-cli PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(facecap-cli PRIVATE facecap_muscle facecap_tracking facecap_synth facecap_pipeline facecap_soak
  facecap_interchange facecap_gltf facecap_stream CLI11::CLI11 ${OpenCV_LIBS})

if(FACECAP_GUI)
  add_subdirectory(gui)
endif()

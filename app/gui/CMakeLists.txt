find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets)
set(CMAKE_AUTOMOC ON)
# The window as a library so the GUI tests drive the same code the application runs.
add_library(facecap_gui STATIC main_window.cpp main_window.h dof_panel.cpp dof_panel.h
  muscle_editor.cpp muscle_editor.h tracking_panel.cpp tracking_panel.h)
target_include_directories(facecap_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facecap_gui PUBLIC facecap_render facecap_muscle facecap_pipeline facecap_synth
  facecap_gltf facecap_stream Qt6::Widgets)
add_executable(facecap gui_main.cpp)
target_link_libraries(facecap PRIVATE facecap_gui)

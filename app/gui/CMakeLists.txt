find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets Charts)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
set(CMAKE_AUTOMOC ON)
# The window as a library so the GUI tests drive the same code the application runs.
add_library(facecap_gui STATIC
  main_window.cpp main_window.h dof_panel.cpp dof_panel.h
  muscle_editor.cpp muscle_editor.h tracking_panel.cpp tracking_panel.h
  pipeline_worker.cpp pipeline_worker.h stereo_view.cpp stereo_view.h
  expression_chart.cpp expression_chart.h source_dialog.cpp source_dialog.h
  calibration_wizard.cpp calibration_wizard.h performer_calibration.cpp performer_calibration.h
  sticker_calibration.cpp sticker_calibration.h)
target_include_directories(facecap_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facecap_gui PUBLIC facecap_render facecap_muscle facecap_pipeline
  facecap_synth facecap_gltf facecap_stream Qt6::Widgets Qt6::Charts opencv_core opencv_imgproc
  opencv_calib3d)
add_executable(facecap gui_main.cpp)
target_link_libraries(facecap PRIVATE facecap_gui)

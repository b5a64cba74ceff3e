# Qt and OpenGL live here and in app/ only: the viewport that draws a deformed face.
find_package(Qt6 6.2 REQUIRED COMPONENTS Core Gui Widgets OpenGL)
set(CMAKE_AUTOMOC ON)
add_library(facecap_render STATIC face_viewport.cpp face_viewport.h)
target_include_directories(facecap_render PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(facecap_render PUBLIC facecap_muscle Qt6::Core Qt6::Gui Qt6::Widgets
  Qt6::OpenGL)

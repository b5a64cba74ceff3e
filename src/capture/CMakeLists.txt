# facecap_capture: frame types, stereo sources (V4L2, IEEE-1394, sessions, image folders,
# videos), frame pairing, the capture worker and session recording / replay.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(DC1394 IMPORTED_TARGET libdc1394-2)
endif()
if(DC1394_FOUND)
  set(FACECAP_DC1394_LIB PkgConfig::DC1394)
else()
  find_path(DC1394_INCLUDE_DIR dc1394/dc1394.h REQUIRED)
  find_library(DC1394_LIBRARY dc1394 REQUIRED)
  add_library(facecap_dc1394_import INTERFACE)
  target_include_directories(facecap_dc1394_import INTERFACE ${DC1394_INCLUDE_DIR})
  target_link_libraries(facecap_dc1394_import INTERFACE ${DC1394_LIBRARY})
  set(FACECAP_DC1394_LIB facecap_dc1394_import)
endif()

facecap_add_library(capture
  SOURCES
    frame.cpp yuv.cpp capture_error.cpp crc32c.cpp stereo_source.cpp frame_pairer.cpp
    paired_stereo_source.cpp
    v4l2_device_ops.cpp v4l2_devices.cpp v4l2_camera.cpp v4l2_stereo_source.cpp
    dc1394_ops.cpp dc1394_stereo_source.cpp
    opencv_image.cpp image_folder_source.cpp video_file_source.cpp
    session_metadata.cpp session_record.cpp session_writer_ops.cpp session_writer.cpp
    session_reader.cpp session_source.cpp indexed_source.cpp
    capture_worker.cpp source_factory.cpp
  DEPS facecap_util Threads::Threads ${OpenCV_LIBS} ${FACECAP_DC1394_LIB})
target_include_directories(facecap_capture PRIVATE ${OpenCV_INCLUDE_DIRS})

# Fake V4L2 and libdc1394 backends and frame helpers for tests (linked by tests only).
add_library(facecap_capture_testing STATIC
  testing/fake_v4l2_device.cpp testing/fake_dc1394.cpp testing/test_frames.cpp)
target_link_libraries(facecap_capture_testing PUBLIC facecap_capture)
target_sources(facecap_capture_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/testing/tsan_suppressions.cpp)

find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
facecap_add_library(tracking
  SOURCES colour_predicate.cpp blob_detector.cpp blob_detector_opencv.cpp stereo_rig.cpp eye_tracker.cpp
          triangulation.cpp head_frame.cpp temporal_filter.cpp assignment.cpp
          marker_template.cpp marker_tracker.cpp calibration.cpp marker_calibration.cpp
  DEPS facecap_capture facecap_util Eigen3::Eigen ${OpenCV_LIBS})

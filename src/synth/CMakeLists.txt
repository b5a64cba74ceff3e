# The synthetic performer: a CPU renderer of the face with markers in a virtual stereo rig.
# OpenCV writes the PNG and JPEG files (imgcodecs) and undistorts the lens warp (calib3d);
# the rendering itself is hand-written on the CPU.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
facecap_add_library(synth
  SOURCES stereo_rig.cpp head_motion.cpp gaze_motion.cpp renderer.cpp
          performer.cpp performer_variation.cpp synth_session.cpp synth_source.cpp webcam.cpp
  DEPS facecap_muscle facecap_tracking facecap_capture facecap_util opencv_core opencv_imgproc opencv_imgcodecs
       opencv_calib3d)

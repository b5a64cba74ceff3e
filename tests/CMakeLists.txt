find_package(GTest REQUIRED)
include(GoogleTest)

# GoogleTest's main() plus removing the temporary folders of passed tests (test_tmp_cleanup.h).
add_library(facecap_test_main STATIC test_main.cpp)
target_include_directories(facecap_test_main PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(facecap_test_main PUBLIC GTest::gtest)

facecap_add_test(util_test util_test.cpp facecap_util)
facecap_add_test(muscle_test muscle_test.cpp facecap_muscle)
facecap_add_test(deformer_test deformer_test.cpp facecap_muscle)
facecap_add_test(simplify_test simplify_test.cpp facecap_muscle)
facecap_add_test(mesh_edit_test mesh_edit_test.cpp facecap_muscle)
facecap_add_test(face_io_test face_io_test.cpp facecap_muscle)
facecap_add_test(geoface_test geoface_test.cpp facecap_muscle)
facecap_add_test(script_test script_test.cpp facecap_muscle)
facecap_add_test(csv_test csv_test.cpp facecap_muscle)  # muscle: tests/test_faces.h
facecap_add_test(cli_test cli_test.cpp facecap_muscle facecap_tracking facecap_stream)  # tracking: OpenCV reads the demo's PNGs; stream: liblo writes the remote control's OSC
target_compile_definitions(cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap-cli>")
add_dependencies(cli_test facecap-cli)
facecap_add_test(ik_test ik_test.cpp facecap_ik)
# The performer model; its real-take tests read ../shared/data/animface (FACECAP_ANIMFACE_DIR).
facecap_add_test(performer_test performer_test.cpp facecap_pipeline)
target_compile_definitions(performer_test PRIVATE
  FACECAP_ANIMFACE_DEFAULT_DIR="${CMAKE_SOURCE_DIR}/../shared/data/animface")
if(FACECAP_GUI)
  find_package(Qt6 REQUIRED COMPONENTS Test)
  facecap_add_gui_test(gui_test gui_test.cpp)
  facecap_add_gui_test(gui_edit_test gui_edit_test.cpp)
endif()
facecap_add_test(tracking_test tracking_test.cpp facecap_tracking)
facecap_add_test(assignment_test assignment_test.cpp facecap_tracking)
facecap_add_test(marker_tracker_test marker_tracker_test.cpp facecap_pipeline)
facecap_add_test(synth_test synth_test.cpp facecap_synth opencv_calib3d)
facecap_add_test(synth_render_test synth_render_test.cpp facecap_synth opencv_calib3d)
facecap_add_test(calibration_test calibration_test.cpp facecap_tracking)
facecap_add_test(marker_calibration_test marker_calibration_test.cpp facecap_pipeline)
facecap_add_test(capture_frame_pairer_test capture_frame_pairer_test.cpp facecap_capture)
facecap_add_test(capture_v4l2_test capture_v4l2_test.cpp facecap_capture_testing)
facecap_add_test(capture_dc1394_test capture_dc1394_test.cpp facecap_capture_testing)
facecap_add_test(capture_worker_test capture_worker_test.cpp facecap_capture_testing)
facecap_add_test(session_record_test session_record_test.cpp facecap_capture_testing)
facecap_add_test(session_recovery_test session_recovery_test.cpp facecap_capture_testing)
facecap_add_test(rbf_test rbf_test.cpp facecap_muscle)
facecap_add_test(pipeline_test pipeline_test.cpp facecap_pipeline facecap_synth)
facecap_add_test(synth_performer_test synth_performer_test.cpp facecap_pipeline facecap_synth)
facecap_add_test(webcam_test webcam_test.cpp facecap_pipeline facecap_synth)
facecap_add_test(process_source_test process_source_test.cpp facecap_pipeline facecap_synth opencv_videoio opencv_imgcodecs)
facecap_add_test(interchange_test interchange_test.cpp facecap_interchange facecap_muscle)
facecap_add_test(import_test import_test.cpp facecap_pipeline facecap_synth)
facecap_add_test(soak_test soak_test.cpp facecap_soak)
facecap_add_test(gltf_test gltf_test.cpp facecap_gltf)
# The Khronos glTF validator (npm gltf-validator, pinned) on GLBs written by facecap-cli.
add_test(NAME GltfValidator.KhronosZeroErrors
  COMMAND ${CMAKE_COMMAND} -D FACECAP_CLI=$<TARGET_FILE:facecap-cli>
          -D NODE_PREFIX=${CMAKE_BINARY_DIR}/node -D VALIDATOR_VERSION=2.0.0-dev.3.10
          -D SCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/gltf/validate.js
          -D OUT_DIR=${CMAKE_BINARY_DIR}/test_tmp/gltf_validator
          -D GEOFACE_DIR=${FACECAP_GEOFACE_DEFAULT_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/gltf/validate.cmake)
set_tests_properties(GltfValidator.KhronosZeroErrors PROPERTIES TIMEOUT 600)
facecap_add_test(stream_test stream_test.cpp facecap_stream)
facecap_add_test(remote_control_test remote_control_test.cpp facecap_stream)
facecap_add_test(interchange_cli_test interchange_cli_test.cpp facecap_gltf facecap_interchange)
target_compile_definitions(interchange_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap-cli>")
add_dependencies(interchange_cli_test facecap-cli)
if(FACECAP_GUI)
  facecap_add_gui_test(gui_interchange_test gui_interchange_test.cpp TEST GuiInterchange)
  add_test(NAME GuiMeasure.ReportSplitsTheLatencyAndTheGuiThread
    COMMAND ${CMAKE_COMMAND} -D FACECAP_GUI_EXE=$<TARGET_FILE:facecap>
            -D OUT_DIR=${CMAKE_BINARY_DIR}/test_tmp/gui_measure -P ${CMAKE_CURRENT_SOURCE_DIR}/gui/measure.cmake)
  set_tests_properties(GuiMeasure.ReportSplitsTheLatencyAndTheGuiThread PROPERTIES TIMEOUT 180)
endif()
facecap_add_test(synth_source_test synth_source_test.cpp facecap_synth)
# The fuzz targets' seeds and crashes replayed in every CI run (fuzz/targets.cmake lists them).
set(FACECAP_FUZZ_REPLAY_SOURCES "")
set(FACECAP_FUZZ_REPLAY_LIBS "")
function(facecap_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "LIBS;SOURCES" ${ARGN})
  set(FACECAP_FUZZ_REPLAY_SOURCES ${FACECAP_FUZZ_REPLAY_SOURCES}
      ${PROJECT_SOURCE_DIR}/fuzz/targets/${name}.cpp PARENT_SCOPE)
  set(FACECAP_FUZZ_REPLAY_LIBS ${FACECAP_FUZZ_REPLAY_LIBS} ${ARG_LIBS} PARENT_SCOPE)
endfunction()
include(${PROJECT_SOURCE_DIR}/fuzz/targets.cmake)
facecap_add_test(fuzz_replay_test fuzz_replay_test.cpp ${FACECAP_FUZZ_REPLAY_LIBS})
target_sources(fuzz_replay_test PRIVATE ${FACECAP_FUZZ_REPLAY_SOURCES}
  ${PROJECT_SOURCE_DIR}/fuzz/fuzz_support.cpp)
target_include_directories(fuzz_replay_test PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_compile_definitions(fuzz_replay_test PRIVATE FACECAP_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")
facecap_add_test(faults_test faults_test.cpp facecap_pipeline facecap_synth)
facecap_add_test(fuzz_regression_test fuzz_regression_test.cpp facecap_pipeline)
target_compile_definitions(fuzz_regression_test PRIVATE FACECAP_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")

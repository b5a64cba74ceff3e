# One line per parser: facecap_fuzz_target(<name> LIBS <libraries> [SOURCES <files in src/>]) for
# fuzz/targets/<name>.cpp, with its seed corpus in fuzz/corpus/<name>/ (crashes land in
# fuzz/crashes/<name>/). LIBS is what the target links in normal builds; SOURCES, when given,
# are the only library sources the instrumented fuzz build compiles for it (with facecap_util),
# which keeps the clang+sanitizer build small: the parser's files, not the whole module.
# Included by fuzz/CMakeLists.txt (the libFuzzer executables fuzz_<name>) and by
# tests/CMakeLists.txt (fuzz_replay_test, which replays every corpus and crash file in CI), so
# a new target is this one line plus its source and its seeds; `./facecap.sh fuzz` runs it.
facecap_fuzz_target(muscle_json LIBS facecap_muscle)
facecap_fuzz_target(geoface_dat LIBS facecap_muscle SOURCES muscle/geoface.cpp muscle/muscle.cpp)
facecap_fuzz_target(script LIBS facecap_muscle SOURCES muscle/script.cpp)
facecap_fuzz_target(rbf LIBS facecap_rbf)
facecap_fuzz_target(marker_template LIBS facecap_tracking
  SOURCES tracking/marker_template.cpp tracking/colour_predicate.cpp capture/yuv.cpp capture/frame.cpp)
facecap_fuzz_target(calibration_yaml LIBS facecap_tracking SOURCES tracking/stereo_rig.cpp)
facecap_fuzz_target(session LIBS facecap_capture
  SOURCES capture/session_metadata.cpp capture/session_reader.cpp capture/session_record.cpp
          capture/crc32c.cpp capture/frame.cpp)
facecap_fuzz_target(c3d LIBS facecap_interchange
  SOURCES interchange/c3d.cpp interchange/trc.cpp interchange/wide_csv.cpp interchange/text_table.cpp
          interchange/marker_trajectories.cpp)
facecap_fuzz_target(trc LIBS facecap_interchange
  SOURCES interchange/c3d.cpp interchange/trc.cpp interchange/wide_csv.cpp interchange/text_table.cpp
          interchange/marker_trajectories.cpp)
facecap_fuzz_target(csv LIBS facecap_interchange
  SOURCES interchange/c3d.cpp interchange/trc.cpp interchange/wide_csv.cpp interchange/text_table.cpp
          interchange/marker_trajectories.cpp)
facecap_fuzz_target(csv_table LIBS facecap_util)
facecap_fuzz_target(remote_control LIBS facecap_stream)

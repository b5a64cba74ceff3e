# Modules in dependency order: each may use only those before it (docs/architecture.md).
facecap_add_library(util SOURCES util/file_util.cpp util/json_util.cpp util/csv.cpp util/process_stats.cpp
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
add_subdirectory(capture)
add_subdirectory(tracking)
facecap_add_library(rbf SOURCES rbf/rbf.cpp DEPS facecap_util Eigen3::Eigen)
facecap_add_library(muscle
  SOURCES muscle/muscle.cpp muscle/face_model.cpp muscle/face_io.cpp muscle/geoface.cpp
          muscle/deformer.cpp muscle/eyes.cpp muscle/mesh_edit.cpp muscle/script.cpp muscle/performance.cpp muscle/presets.cpp muscle/personalise.cpp
          muscle/simplify.cpp
  DEPS facecap_util facecap_rbf Eigen3::Eigen OpenMeshCore OpenMeshTools nlohmann_json::nlohmann_json)
# Only face_io.cpp needs the checkout's path (an absolute path in every command line would defeat
# the compiler cache across checkouts).
set_source_files_properties(muscle/face_io.cpp PROPERTIES
  COMPILE_DEFINITIONS "FACECAP_ASSETS_DIR=\"${FACECAP_ASSETS_DIR}\"")
# Marker trajectories in and out (C3D, TRC, wide CSV); no Qt, used by pipeline/import.
facecap_add_library(interchange
  SOURCES interchange/marker_trajectories.cpp interchange/c3d.cpp interchange/trc.cpp
          interchange/wide_csv.cpp interchange/text_table.cpp
  DEPS facecap_util Eigen3::Eigen)
facecap_add_library(ik SOURCES ik/ik_solver.cpp ik/expression.cpp ik/performer.cpp DEPS facecap_muscle)
# Interchange: glTF export (uses muscle only).
facecap_add_library(gltf SOURCES gltf/gltf_export.cpp DEPS facecap_muscle nlohmann_json::nlohmann_json)
# Live streaming over UDP: OSC/VMC (liblo) and Unreal's Live Link Face packets, sent; and the
# Live Link Face app's recording remote control, received (bound to loopback unless told otherwise).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
facecap_add_library(stream SOURCES stream/blend_map.cpp stream/osc_streamer.cpp stream/live_link_face.cpp stream/remote_control.cpp DEPS facecap_muscle PkgConfig::LIBLO)
add_subdirectory(synth)
facecap_add_library(pipeline SOURCES pipeline/pipeline.cpp pipeline/offline.cpp pipeline/performance_writer.cpp
  pipeline/import.cpp pipeline/camera_offset.cpp DEPS facecap_ik facecap_tracking facecap_capture facecap_interchange)
# The soak run: the synthetic performer live through the pipeline (facecap-cli soak).
facecap_add_library(soak SOURCES pipeline/soak.cpp DEPS facecap_pipeline facecap_synth)
if(FACECAP_GUI)
  add_subdirectory(render)
endif()

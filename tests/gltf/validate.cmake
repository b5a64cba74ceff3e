# ctest driver for GltfValidator.KhronosZeroErrors: installs the pinned npm package gltf-validator
# into the build tree once (later runs reuse it, no download), writes GLBs with facecap-cli and
# validates them under Node.js. Fails (never skips) with a message saying what to do.
# -D FACECAP_CLI=… -D NODE_PREFIX=… -D VALIDATOR_VERSION=… -D SCRIPT=validate.js -D OUT_DIR=…
# -D GEOFACE_DIR=…
find_program(NODE node)
find_program(NPM npm)
if(NOT NODE OR NOT NPM)
  message(FATAL_ERROR "Node.js/npm not found (node='${NODE}', npm='${NPM}'): run './facecap.sh deps' "
                      "(installs Debian's nodejs and npm) or put node and npm on PATH")
endif()

set(pkg "${NODE_PREFIX}/node_modules/gltf-validator/package.json")
set(have "")
if(EXISTS "${pkg}")
  file(READ "${pkg}" pkg_json)
  string(JSON have ERROR_VARIABLE ignored GET "${pkg_json}" version)
endif()
if(NOT have STREQUAL VALIDATOR_VERSION)
  message(STATUS "installing gltf-validator@${VALIDATOR_VERSION} into ${NODE_PREFIX}")
  file(MAKE_DIRECTORY "${NODE_PREFIX}")
  execute_process(COMMAND "${NPM}" install --prefix "${NODE_PREFIX}" --no-audit --no-fund
                          --no-save "gltf-validator@${VALIDATOR_VERSION}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS "${pkg}")
    message(FATAL_ERROR "could not install the npm package gltf-validator@${VALIDATOR_VERSION} into "
                        "${NODE_PREFIX} (npm exit ${rc}); the glTF validation needs it and the npm "
                        "registry. npm said:\n${out}\n${err}")
  endif()
endif()

if(DEFINED ENV{FACECAP_GEOFACE_DIR} AND NOT "$ENV{FACECAP_GEOFACE_DIR}" STREQUAL "")
  set(GEOFACE_DIR "$ENV{FACECAP_GEOFACE_DIR}")
endif()
file(REMOVE_RECURSE "${OUT_DIR}")
file(MAKE_DIRECTORY "${OUT_DIR}")
set(glbs "")
foreach(spec IN ITEMS "default" "geoface:${GEOFACE_DIR}")
  string(REGEX REPLACE ":.*" "" name "${spec}")
  foreach(mode IN ITEMS demo still)
    set(glb "${OUT_DIR}/${name}_${mode}.glb")
    set(args gltf --face "${spec}" --out "${glb}")
    if(mode STREQUAL "demo")
      list(APPEND args --demo)
    endif()
    execute_process(COMMAND "${FACECAP_CLI}" ${args} RESULT_VARIABLE rc ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "facecap-cli ${args} failed (exit ${rc}): ${err}")
    endif()
    list(APPEND glbs "${glb}")
  endforeach()
endforeach()

# Degenerate performances: a single dofs.csv row, and capture timestamps far from 0.
file(WRITE "${OUT_DIR}/one.csv" "frame,time_s,jaw\n0,5.0,0.2\n")
file(WRITE "${OUT_DIR}/epoch.csv" "frame,time_s,jaw,gaze_yaw\n0,1e9,0.2,0.1\n1,1000000000.0333,0.1,-0.2\n")
foreach(csv IN ITEMS one epoch)
  set(glb "${OUT_DIR}/geoface_${csv}.glb")
  execute_process(COMMAND "${FACECAP_CLI}" gltf --face "geoface:${GEOFACE_DIR}" --dofs "${OUT_DIR}/${csv}.csv"
                          --out "${glb}" RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "facecap-cli gltf --dofs ${csv}.csv failed (exit ${rc}): ${err}")
  endif()
  list(APPEND glbs "${glb}")
endforeach()

execute_process(COMMAND "${NODE}" "${SCRIPT}" "${NODE_PREFIX}/node_modules/gltf-validator" ${glbs}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the Khronos glTF validator reported errors (or could not run, exit ${rc}); see above")
endif()
message("GltfValidator: ${glbs}: 0 errors")

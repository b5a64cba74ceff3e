# libFuzzer targets for every parser (docs/robustness.md). Built only with -DFACECAP_FUZZ=ON and
# clang (the top-level CMakeLists.txt adds -fsanitize=fuzzer-no-link,address,undefined to the
# whole build so the libraries are instrumented); `./facecap.sh fuzz` configures, builds and
# runs them in build/fuzz.
add_library(facecap_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(facecap_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(facecap_fuzz_support PUBLIC facecap_util)

find_package(OpenCV REQUIRED COMPONENTS core)

set(FACECAP_FUZZ_TARGETS "")
function(facecap_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "LIBS;SOURCES" ${ARGN})
  list(TRANSFORM ARG_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
  add_executable(fuzz_${name} targets/${name}.cpp ${ARG_SOURCES})
  target_compile_definitions(fuzz_${name} PRIVATE FACECAP_LIBFUZZER)
  if(ARG_SOURCES)
    target_include_directories(fuzz_${name} PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(fuzz_${name} PRIVATE facecap_fuzz_support facecap_util opencv_core)
  else()
    target_link_libraries(fuzz_${name} PRIVATE facecap_fuzz_support ${ARG_LIBS})
  endif()
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(FACECAP_FUZZ_TARGETS ${FACECAP_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()
include(targets.cmake)

# The list `./facecap.sh fuzz` runs, one name a line.
string(REPLACE ";" "\n" _fuzz_list "${FACECAP_FUZZ_TARGETS}")
file(WRITE ${CMAKE_BINARY_DIR}/fuzz_targets.txt "${_fuzz_list}\n")
add_custom_target(fuzz_all)
foreach(name ${FACECAP_FUZZ_TARGETS})
  add_dependencies(fuzz_all fuzz_${name})
endforeach()

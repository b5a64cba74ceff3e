# facecap_add_library(NAME SOURCES a.cpp b.cpp DEPS lib...)
# One static library per src/ module; includes are written relative to src/.
function(facecap_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(facecap_${name} STATIC ${ARG_SOURCES})
  target_include_directories(facecap_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(facecap_${name} PUBLIC ${ARG_DEPS})
  target_compile_definitions(facecap_${name} PUBLIC FACECAP_VERSION="${PROJECT_VERSION}")
endfunction()

# facecap_add_test(NAME source.cpp lib...) — a GoogleTest executable registered with CTest.
function(facecap_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} facecap_test_main)
  target_compile_definitions(${name} PRIVATE
    FACECAP_GEOFACE_DEFAULT_DIR="${FACECAP_GEOFACE_DEFAULT_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "FACECAP_TEST_TMPDIR=${CMAKE_BINARY_DIR}/test_tmp")
endfunction()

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

# facecap_add_gui_test(NAME source.cpp [TEST test-name]) — a Qt GUI test executable (GoogleTest
# under tests/gui_test_main.h, run as one CTest test under Xvfb by the caller's DISPLAY).
function(facecap_add_gui_test name source)
  cmake_parse_arguments(ARG "" "TEST" "" ${ARGN})
  if(NOT ARG_TEST)
    set(ARG_TEST ${name})
  endif()
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE facecap_gui Qt6::Test GTest::gtest)
  target_compile_definitions(${name} PRIVATE FACECAP_GEOFACE_DEFAULT_DIR="${FACECAP_GEOFACE_DEFAULT_DIR}")
  add_test(NAME ${ARG_TEST} COMMAND ${name})
  set_tests_properties(${ARG_TEST} PROPERTIES ENVIRONMENT "FACECAP_TEST_TMPDIR=${CMAKE_BINARY_DIR}/test_tmp" TIMEOUT 300)
endfunction()

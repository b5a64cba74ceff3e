# The generator of the project's own default head; a test checks that the committed asset is
# exactly its output.
add_executable(make_default_head make_default_head.cpp)
target_link_libraries(make_default_head PRIVATE Eigen3::Eigen)
if(FACECAP_TESTS)
  add_test(NAME default_head_matches_generator
    COMMAND ${CMAKE_COMMAND} -DGENERATOR=$<TARGET_FILE:make_default_head>
      -DOUT=${CMAKE_BINARY_DIR}/test_tmp/default_head -DASSET=${FACECAP_ASSETS_DIR}/faces/default
      -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_default_head.cmake)
endif()

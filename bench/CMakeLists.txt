# Speed is measured here with Google Benchmark, never asserted by a timed unit test.
find_package(benchmark REQUIRED)

add_executable(forward_model_bench forward_model_bench.cpp)
target_link_libraries(forward_model_bench PRIVATE facecap_muscle benchmark::benchmark_main)

add_executable(synth_bench synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE facecap_synth benchmark::benchmark_main)

add_executable(ik_bench ik_bench.cpp)
target_link_libraries(ik_bench PRIVATE facecap_ik benchmark::benchmark_main)

add_executable(capture_bench capture_bench.cpp)
target_link_libraries(capture_bench PRIVATE facecap_capture_testing benchmark::benchmark_main)

add_executable(tracking_bench tracking_bench.cpp)
target_link_libraries(tracking_bench PRIVATE facecap_pipeline facecap_synth benchmark::benchmark_main)

add_executable(scaling_bench scaling_bench.cpp)
target_link_libraries(scaling_bench PRIVATE facecap_ik facecap_synth facecap_tracking benchmark::benchmark_main)

add_executable(video_bench video_bench.cpp)
target_link_libraries(video_bench PRIVATE facecap_pipeline facecap_synth opencv_videoio benchmark::benchmark_main)

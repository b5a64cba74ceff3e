// ThreadSanitizer suppressions compiled into every test that links facecap_capture_testing.
//
// OpenCV's imgcodecs (imread / imencode / imdecode) initialises GDAL, whose CPL mutex helpers
// take two of GDAL's own mutexes in both orders on the main thread; TSan reports that as a
// lock-order inversion inside libgdal, an uninstrumented system library with no capture code on
// the stack. Only that library is suppressed; every report in facecap code still fails a test.
#if defined(__SANITIZE_THREAD__)
extern "C" const char* __tsan_default_suppressions() { return "deadlock:libgdal.so\n"; }
#endif

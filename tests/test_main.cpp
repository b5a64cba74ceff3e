// main() of the GoogleTest programs: GoogleTest's own, plus removing the temporary folders of
// the tests that passed (test_tmp_cleanup.h).
#include <gtest/gtest.h>

#include "test_tmp_cleanup.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  facecap::test_tmp::InstallTempDirCleanup();
  return RUN_ALL_TESTS();
}

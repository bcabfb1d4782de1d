// What every suite shares (tests/support): where the sources, the test data
// and the binaries are, and temporary folders that parallel test processes
// cannot collide on.
//
// The paths live in one generated translation unit (paths.cc, from
// tests/CMakeLists.txt), so that no other test file's compile line names the
// checkout's folder: ccache then reuses the test objects across clones.
#pragma once

#include <filesystem>
#include <string>

namespace selene_test {

// The source tree this suite was configured from.
std::string SourceDir();

// The built `selene` binary and the lean CAN flood sender.
std::string SeleneBinary();
std::string CanFloodBinary();
// The network-fault tests' impaired link and DDS peer (tests/interop).
std::string NetemLinkBinary();
std::string DdsFaultPeerBinary();

// A file of the committed test data (tests/data; SOURCES.md says what each
// is), or $SELENE_TEST_DATA_DIR/RELATIVE where that is set. A missing file
// throws std::runtime_error naming the path it looked for, so a test fails
// with that message rather than reading nothing.
std::filesystem::path DataFile(const std::string& relative);

// The data folder DataFile reads (for listing it).
std::filesystem::path DataDir();

// An empty folder for the running test: under the process's own folder
// (testing::TempDir()/selene-<pid>, removed when the process exits unless
// SELENE_TEST_KEEP_TMP is set), named after the test suite, the test and
// NAME; emptied on each call. Two tests, or two processes of one test under
// parallel ctest, never share one.
std::filesystem::path TempDir(const std::string& name);

// A path NAME in the running test's own folder (created; NAME itself is not
// created or removed), for tests that write a few files side by side.
std::filesystem::path TempPath(const std::string& name);

}  // namespace selene_test

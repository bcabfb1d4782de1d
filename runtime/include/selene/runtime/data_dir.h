// Where Selene finds its data at run time: the vehicle files, the console
// page, the rules, the photometry, the soils and the shipped scenarios, in
// the source tree's layout (vehicle/models/ler.yaml, hmi_bridge/web, ...)
// under one folder, so that scenarios still find each other and their
// vehicle files by relative path. Never a path compiled in from the source
// tree: the binary looks beside itself, so an install, a moved build or a
// package works the same (ARCHITECTURE.md, "Modules").
#pragma once

#include <filesystem>
#include <string_view>

namespace selene {

// The data folder, the first of:
//   $SELENE_DATA_DIR, when set (then it must be a folder: no fallback);
//   <folder of the executable>/share/selene: a build tree, where CMake
//     links the source's data folders at configure time;
//   <folder of the executable>/../share/selene: an install (bin/selene).
// The build tree comes first so that a build beside an older install
// (prefix/build/selene and prefix/share/selene) reads its own data. Throws
// selene::Error naming what it looked for and SELENE_DATA_DIR.
std::filesystem::path DataDir();

// A file or folder of the data folder by its relative path, e.g.
// DataFile("vehicle/models/ler.yaml"); throws selene::Error naming the full
// path and SELENE_DATA_DIR when it is missing.
std::filesystem::path DataFile(std::string_view relative);

}  // namespace selene

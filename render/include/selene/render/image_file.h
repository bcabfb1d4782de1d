// Images of rendered frames: files (PNG or JPEG, and the linear radiance as
// a float TIFF) and JPEG bytes for the links and the operator's console (a
// frame, any 8-bit RGB image, a frame with a caption, a JPEG re-encoded to
// fit). Images are RGB, 3 bytes a pixel, row 0 at the top. Safe to call from
// several threads at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "selene/render/renderer.h"

namespace selene::render {

// Writes an 8-bit frame as PNG or JPEG (by the extension). Throws
// selene::Error naming the file when the extension is unknown or the write fails.
void WriteImage(const std::filesystem::path& file, const Frame& frame);
// Writes the linear radiance as a 32-bit float TIFF.
void WriteRadiance(const std::filesystem::path& file, const Frame& frame);

// JPEG bytes of a width x height RGB image at quality 0..100.
std::string EncodeJpeg(int width, int height, const std::vector<uint8_t>& rgb, int quality);
std::string EncodeJpeg(const Frame& frame, int quality);
// The frame with the caption's lines printed in its top-left corner: white
// text on a dark band, so it reads over bright regolith and black sky alike
// (no lines: EncodeJpeg).
std::string EncodeCaptionedJpeg(const Frame& frame, const std::vector<std::string>& caption, int quality);
// The same image at falling quality (60, 45, 30, 15) until it takes at most
// max_bytes; false, and jpeg unchanged, when none does or it cannot be decoded.
bool ShrinkJpeg(std::string* jpeg, size_t max_bytes);

}  // namespace selene::render

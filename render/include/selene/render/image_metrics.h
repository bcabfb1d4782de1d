// How alike two rendered views are, for the predictive display's figures
// (`selene bench predict`): the predicted view against the real view
// rendered for the same instant.
#pragma once

#include <optional>

#include "selene/render/renderer.h"

namespace selene::render {

// The structural similarity index of two frames' 8-bit grey images (Wang,
// Bovik, Sheikh and Simoncelli 2004, "Image quality assessment: from error
// visibility to structural similarity", IEEE Trans. Image Processing 13(4)
// 600-612): the local SSIM with their 11 x 11 Gaussian window (sigma 1.5),
// K1 = 0.01, K2 = 0.03, L = 255, averaged over the pixels whose window lies
// inside the image. 1 for identical images. Throws selene::Error when the
// frames differ in size, have no rgb, or are smaller than the window.
double Ssim(const Frame& a, const Frame& b);

// The horizon's angle in the image (degrees, counter-clockwise as seen, 0
// level): a least-squares line through the topmost ground pixel of every
// column whose top pixel is sky (world positions are NaN for the sky, so
// the frame needs FrameRequest::positions). nullopt when fewer than a fifth
// of the columns show both sky and ground.
std::optional<double> HorizonAngleDeg(const Frame& frame);

}  // namespace selene::render

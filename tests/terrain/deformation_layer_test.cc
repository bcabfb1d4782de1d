// The deformation layer: cells keyed by position, values that only grow,
// an LRU of blocks under a byte budget, and errors naming the key.
#include "selene/terrain/deformation_layer.h"

#include <string>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::terrain {
namespace {

TEST(DeformationLayer, CellsHoldTheDeepestRutAndTheLargestPressure) {
  DeformationLayer layer;  // 5 cm cells
  EXPECT_EQ(layer.At(1.0, 2.0).rut_depth_m, 0.0f);
  layer.Press(1.01, 2.01, 0.03, 2e4);
  // the same cell ([1.00, 1.05) x [2.00, 2.05)), not its neighbours
  EXPECT_FLOAT_EQ(layer.At(1.04, 2.04).rut_depth_m, 0.03f);
  EXPECT_FLOAT_EQ(layer.At(1.00, 2.00).max_pressure_pa, 2e4f);
  EXPECT_EQ(layer.At(1.06, 2.01).rut_depth_m, 0.0f);
  EXPECT_EQ(layer.At(0.99, 2.01).rut_depth_m, 0.0f);
  // a shallower, lighter pass leaves it; a deeper one deepens it
  layer.Press(1.02, 2.02, 0.01, 1e4);
  EXPECT_FLOAT_EQ(layer.At(1.02, 2.02).rut_depth_m, 0.03f);
  EXPECT_FLOAT_EQ(layer.At(1.02, 2.02).max_pressure_pa, 2e4f);
  layer.Press(1.02, 2.02, 0.04, 1e4);
  EXPECT_FLOAT_EQ(layer.At(1.02, 2.02).rut_depth_m, 0.04f);
  // negative coordinates: cells below zero are their own
  layer.Press(-0.01, -0.01, 0.02, 1);
  EXPECT_FLOAT_EQ(layer.At(-0.04, -0.04).rut_depth_m, 0.02f);
  EXPECT_EQ(layer.At(0.01, 0.01).rut_depth_m, 0.0f);
  EXPECT_EQ(layer.At(-0.06, -0.01).rut_depth_m, 0.0f);
  EXPECT_DOUBLE_EQ(layer.CellCentre(-0.01), -0.025);
}

TEST(DeformationLayer, ALineAcrossAWheelPressesEveryCellUnderIt) {
  DeformationLayer layer;
  layer.PressLine(3.02, -0.14, 3.02, 0.14, 0.02, 1e4);
  for (double y = -0.14; y <= 0.14; y += 0.01) EXPECT_FLOAT_EQ(layer.At(3.02, y).rut_depth_m, 0.02f) << y;
  EXPECT_EQ(layer.At(3.02, 0.16).rut_depth_m, 0.0f);
  EXPECT_EQ(layer.At(3.02, -0.16).rut_depth_m, 0.0f);
  EXPECT_EQ(layer.At(3.07, 0.0).rut_depth_m, 0.0f);
  // the renderer's window: cells east then north, from the cell holding
  // (2.91, -0.19): x from 2.90, y from -0.20
  const std::vector<float> w = layer.RutDepths(2.91, -0.19, 4, 8);
  ASSERT_EQ(w.size(), 32u);
  int pressed = 0;
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 4; ++i) {
      if (w[static_cast<size_t>(j * 4 + i)] > 0) {
        ++pressed;
        EXPECT_EQ(i, 2) << j;  // the column of x in [3.00, 3.05)
        EXPECT_GE(j, 1);       // y in [-0.15, 0.15)
        EXPECT_LE(j, 6);
      }
    }
  }
  EXPECT_EQ(pressed, 6);
}

// A budget of four blocks of 4 x 4 cells: a fifth block evicts the least
// recently written one, whose ground is virgin again; memory never exceeds
// the budget.
TEST(DeformationLayer, TheBudgetBoundsMemoryAndEvictsTheOldestRuts) {
  DeformationLayerParams p;
  p.cell_m = 0.1;
  p.block_cells = 4;  // 0.4 m blocks
  p.budget_bytes = 4 * 4 * 4 * static_cast<int64_t>(sizeof(SoilDeformation));
  DeformationLayer layer(p);
  for (int k = 0; k < 4; ++k) layer.Press(0.4 * k + 0.1, 0.1, 0.01 * (k + 1), 1);
  EXPECT_EQ(layer.stats().blocks, 4);
  layer.Press(0.1, 0.1, 0.01, 1);  // block 0 written again: now the newest
  layer.Press(2.1, 0.1, 0.05, 1);  // a fifth: block 1 goes
  EXPECT_EQ(layer.stats().blocks, 4);
  EXPECT_EQ(layer.stats().evictions, 1);
  EXPECT_LE(layer.stats().peak_bytes, p.budget_bytes);
  EXPECT_FLOAT_EQ(layer.At(0.1, 0.1).rut_depth_m, 0.01f);
  EXPECT_EQ(layer.At(0.5, 0.1).rut_depth_m, 0.0f);
  EXPECT_FLOAT_EQ(layer.At(0.9, 0.1).rut_depth_m, 0.03f);
  EXPECT_FLOAT_EQ(layer.At(2.1, 0.1).rut_depth_m, 0.05f);
  // a window of 3 x 3 blocks does not fit four: refused, naming the key
  try {
    layer.Reserve(0.6, 0.6, 0.5);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("deformation.budget_bytes"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(layer.Reserve(0.2, 0.2, 0.1));
  layer.Clear();
  EXPECT_EQ(layer.stats().bytes, 0);
  EXPECT_EQ(layer.At(2.1, 0.1).rut_depth_m, 0.0f);
}

TEST(DeformationLayer, BadParametersNameTheKey) {
  const auto message = [](DeformationLayerParams p) {
    try {
      DeformationLayer layer(p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  DeformationLayerParams p;
  p.cell_m = 0;
  EXPECT_NE(message(p).find("deformation.cell_m"), std::string::npos);
  p = {};
  p.block_cells = 0;
  EXPECT_NE(message(p).find("deformation.block_cells"), std::string::npos);
  p = {};
  p.budget_bytes = 100;
  EXPECT_NE(message(p).find("deformation.budget_bytes 100 holds no block"), std::string::npos) << message(p);
}

}  // namespace
}  // namespace selene::terrain

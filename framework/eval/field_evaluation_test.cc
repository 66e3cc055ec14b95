#include "framework/eval/field_evaluation.h"

#include <gtest/gtest.h>

namespace ccgs::eval {
namespace {

TEST(StructureObjects, WallsFloorAndCeilingByTheirWholeClassName) {
  const std::vector<io::ObjectInfo> objects = {{1, "floor"}, {2, "Ceiling"}, {3, "wall"},   {4, "wall-plug"},
                                               {5, "table"}, {6, "WALL"},    {7, "floors"}, {8, ""}};
  EXPECT_EQ(StructureObjects(objects), (std::vector<sdk::label_t>{1, 2, 3, 6}));
  EXPECT_TRUE(StructureObjects({}).empty());
}

}  // namespace
}  // namespace ccgs::eval

#include "core/diamond.h"
#include <gtest/gtest.h>
namespace diamesh { namespace {
TEST(Diamond, Placeholder) { EXPECT_TRUE(Diamond::FromCentre(2, 2, Point{1, 1}).has_value()); }
}}

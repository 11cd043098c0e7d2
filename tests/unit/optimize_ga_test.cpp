#include "boodle/optimize/ga.hpp"

#include <gtest/gtest.h>

#include "boodle/optimize/fitness.hpp"

#include <gtest/gtest.h>

#include "boodle/optimize/genome.hpp"

#include <gtest/gtest.h>

#include "boodle/optimize/genome.hpp"

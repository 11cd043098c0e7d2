#include "boodle/optimize/ga.hpp"

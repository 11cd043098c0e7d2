#include "boodle/optimize/fitness.hpp"

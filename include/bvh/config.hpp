#pragma once
/// \file config.hpp
/// Kept for code that included it: the compiler hints now live in platform.hpp.

#include "bvh/platform.hpp"

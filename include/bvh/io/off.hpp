#pragma once
/// \file off.hpp
/// OFF mesh I/O: `load_off` / `read_off` / `parse_off` (off_read.hpp), `save_off` /
/// `write_off` (off_write.hpp) and their exception `OffError` (off_error.hpp).
/// Not included by bvh/bvh.hpp: a program that never touches files compiles no I/O.

#include "bvh/io/off_error.hpp"
#include "bvh/io/off_read.hpp"
#include "bvh/io/off_write.hpp"

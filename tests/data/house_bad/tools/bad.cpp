// A fixture for tools/ci/house_check.py: product code including a test header.
#include "../tests/support/test_robots.hpp"

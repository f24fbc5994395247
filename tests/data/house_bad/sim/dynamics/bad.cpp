// A fixture for tools/ci/house_check.py: the plant including the controller's model.
#include "ff/firmware/model/free_floating_model.hpp"

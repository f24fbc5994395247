// Instantiates the model for the configured joint counts under the firmware rules.
#include "free_floating_model.ipp"

#include "ff/firmware/joint_counts.hpp"

namespace ff::model {

#define FF_INSTANTIATE(N) template class Model<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::model

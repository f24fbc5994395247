#pragma once
// The host side of the stored configuration (firmware/app/include/ff/firmware/app/stored_config.hpp): from a scenario to
// the bytes a target's firmware reads, and back (for a Linux build of the firmware that reads the
// block from a file). The configuration is the one the host runs build: executive_config(),
// fault_config<N>() and to_model_params<N>() of the same scenario, mode and drive.
#include <cstdint>
#include <string>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/app/stored_config.hpp"
#include "ff/firmware/model/model_params.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/setup.hpp"  // controller_config: what a run and its stored configuration are made of

namespace ff::tools {

// Appends the stored configuration of `config` and `params` to `out` (layout in stored_config.hpp).
template <int N>
void encode_stored_config(const app::ControllerConfig<N>& config, const model::ModelParams<N>& params,
                          std::vector<std::uint8_t>& out);

// The scenario's stored configuration into `out` (replaced). The bytes are read back with the
// firmware's reader before they are returned, so what is written is what a target accepts. False
// with `error` naming the scenario's file and what is wrong (a joint count the firmware is not
// built for, Σ_E not on the last link, a value out of the firmware's range).
bool write_stored_config(const description::Scenario& s, description::Mode mode, description::VelocityDrive drive,
                         std::vector<std::uint8_t>& out, std::string& error);

// Reads a stored configuration file whole and its header: the caller picks N from h.joints, then
// decodes with decode_stored_config<N>. False with `error` naming the file.
bool load_stored_config_file(const std::string& path, std::vector<std::uint8_t>& bytes, app::StoredConfigHeader& h,
                             std::string& error);
// The configuration in `bytes` (a whole stored configuration, header first) through the
// firmware's reader. False with `error` (prefixed by `who`, e.g. the file's name).
template <int N>
bool decode_stored_config(const std::vector<std::uint8_t>& bytes, const std::string& who, app::ControllerConfig<N>& config,
                          model::ModelParams<N>& params, std::string& error);

}  // namespace ff::tools

#pragma once
// The run summary's JSON files, written with nlohmann/json: summary.json of every run (the direct
// run, the virtual bus, freefloat-sim over SocketCAN) and freefloat-fw's fault_summary.json (the
// fault-protection part alone: the firmware process sees no plant). One writer for all, so the
// keys and their meaning are the same whichever transport ran. Host code; needs only
// run_summary.hpp, so freefloat-fw's build without the host tools uses it too.
#include <string>

#include "ff/tools/run/run_summary.hpp"

namespace ff::tools {

// The whole summary as JSON text (an object, indented by 2), and the fault-protection part alone
// (the object summary.json holds under "fault_protection").
[[nodiscard]] std::string summary_json(const RunSummary& s);
[[nodiscard]] std::string fault_summary_json(const RunSummary& s);

// Write them to `path` (summary.json, fault_summary.json); false with `error` if the file cannot
// be written.
bool write_summary_json(const RunSummary& s, const std::string& path, std::string& error);
bool write_fault_summary_json(const RunSummary& s, const std::string& path, std::string& error);

// A two-process run: DIR/fault_summary.json (the firmware's) into DIR/summary.json (the
// simulator's) as its fault_protection and outcome. False with `error` if either cannot be read.
bool merge_fault_summary(const std::string& dir, std::string& error);

}  // namespace ff::tools

// freefloat-dictionary: the command, telemetry and event dictionary of the controller, written as
// JSON from the macros that define them in the firmware (FF_COMMANDS, FF_GOTO_ARGS,
// FF_COMMAND_REFUSALS, FF_COMMAND_EVENTS, FF_TELEMETRY, FF_FAULTS), so it cannot drift from the
// code. The ground tools (tools/ground/) decode the link's datagrams with it.
//
//   freefloat-dictionary [--out FILE]     (default: standard output)
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "ff/firmware/app/commands.hpp"
#include "ff/firmware/app/ground_protocol.hpp"
#include "ff/firmware/fault/fault.hpp"

namespace {

using Json = nlohmann::ordered_json;
namespace app = ff::app;
namespace fault = ff::fault;
namespace ground = ff::app::ground;

Json type_sizes() { return Json{{"u8", 1}, {"i8", 1}, {"u16", 2}, {"u32", 4}, {"i32", 4}, {"u64", 8}, {"f64", 8}}; }

Json commands() {
  Json goto_args = Json::array();
#define FF_DICT_ARG(name, type, count, unit, range) \
  goto_args.push_back(Json{{"name", name}, {"type", type}, {"count", count}, {"unit", unit}, {"range", range}});
  FF_GOTO_ARGS(FF_DICT_ARG)
#undef FF_DICT_ARG
  Json list = Json::array();
#define FF_DICT_COMMAND(e, id, name, doc)                                                                    \
  list.push_back(Json{{"id", id},                                                                            \
                      {"name", name},                                                                        \
                      {"description", doc},                                                                  \
                      {"arguments", std::string(name) == "goto" ? goto_args : Json::array()}});
  FF_COMMANDS(FF_DICT_COMMAND)
#undef FF_DICT_COMMAND
  return list;
}

Json refusals() {
  Json list = Json::array();
#define FF_DICT_REFUSAL(e, code, name, doc) list.push_back(Json{{"code", code}, {"name", name}, {"description", doc}});
  FF_COMMAND_REFUSALS(FF_DICT_REFUSAL)
#undef FF_DICT_REFUSAL
  return list;
}

Json telemetry() {
  Json list = Json::array();
#define FF_DICT_CHANNEL(e, id, name, type, count, unit, doc)                                                 \
  list.push_back(Json{{"id", id},                                                                            \
                      {"name", name},                                                                        \
                      {"type", type},                                                                        \
                      {"count", (count) == 0 ? Json("joints") : Json(count)},                                \
                      {"unit", unit},                                                                        \
                      {"description", doc}});
  FF_TELEMETRY(FF_DICT_CHANNEL)
#undef FF_DICT_CHANNEL
  return list;
}

Json faults() {
  Json list = Json::array();
  int bit = 0;
#define FF_DICT_FAULT(e, name, reaction, escalate, resettable)                                               \
  list.push_back(Json{{"id", bit},                                                                           \
                      {"name", name},                                                                        \
                      {"severity", fault::SafetyMode::reaction == fault::SafetyMode::kSafeHold ? "critical" : "warning"}, \
                      {"reaction", fault::to_string(fault::SafetyMode::reaction)},                            \
                      {"escalates_after_frames", escalate},                                                  \
                      {"cleared_by_fault_reset", resettable}});                                              \
  ++bit;
  FF_FAULTS(FF_DICT_FAULT)
#undef FF_DICT_FAULT
  return list;
}

Json command_events() {
  Json list = Json::array();
#define FF_DICT_EVENT(e, code, name, severity, doc) \
  list.push_back(Json{{"code", code}, {"name", name}, {"severity", severity}, {"description", doc}});
  FF_COMMAND_EVENTS(FF_DICT_EVENT)
#undef FF_DICT_EVENT
  return list;
}

Json dictionary() {
  Json modes = Json::array();
  for (int m = 0; m <= static_cast<int>(fault::SafetyMode::kDisabled); ++m)
    modes.push_back(Json{{"id", m}, {"name", fault::to_string(static_cast<fault::SafetyMode>(m))}});
  Json sources = Json::array();
  for (int s = 0; s < static_cast<int>(app::CommandSource::kCount); ++s)
    sources.push_back(Json{{"id", s}, {"name", app::to_string(static_cast<app::CommandSource>(s))}});
  Json d;
  d["generator"] = "freefloat-dictionary, from the firmware's macros; do not edit";
  d["protocol"] = Json{
      {"magic", ground::kMagic},
      {"version", ground::kVersion},
      {"byte_order", "little-endian; f64 as IEEE-754 bits"},
      {"max_datagram", ground::kMaxDatagram},
      {"header", Json::array({Json{{"name", "magic"}, {"type", "u16"}}, Json{{"name", "version"}, {"type", "u8"}},
                              Json{{"name", "kind"}, {"type", "u8"}}, Json{{"name", "sequence"}, {"type", "u32"}}})},
      {"kinds", Json{{"telemetry", static_cast<int>(ground::Kind::kTelemetry)},
                     {"event", static_cast<int>(ground::Kind::kEvent)},
                     {"command", static_cast<int>(ground::Kind::kCommand)},
                     {"ack", static_cast<int>(ground::Kind::kAck)}}},
      {"telemetry_layout", "u8 joints, then every channel in order, count values of its type ('joints': one per joint)"},
      {"event_layout",
       Json{{"common", Json::array({Json{{"name", "event_sequence"}, {"type", "u64"}}, Json{{"name", "frame"}, {"type", "u64"}},
                                    Json{{"name", "log"}, {"type", "u8"}, {"values", Json{{"1", "fault"}, {"2", "command"}}}}})},
            {"fault", Json::array({Json{{"name", "fault"}, {"type", "u8"}, {"note", "faults[].id; 255: a mode change"}},
                                   Json{{"name", "source"}, {"type", "i8"}, {"note", "joint 0..N-1, navigation N, 64+b bus b, -1 none"}},
                                   Json{{"name", "mode"}, {"type", "u8"}, {"note", "the mode after the event"}},
                                   Json{{"name", "value"}, {"type", "f64"}}})},
            {"command", Json::array({Json{{"name", "kind"}, {"type", "u8"}, {"note", "command_events[].code"}},
                                     Json{{"name", "command"}, {"type", "u8"}, {"note", "commands[].id"}},
                                     Json{{"name", "source"}, {"type", "u8"}, {"note", "sources[].id"}},
                                     Json{{"name", "command_sequence"}, {"type", "u32"}},
                                     Json{{"name", "reason"}, {"type", "u8"}, {"note", "refusals[].code"}}})}}},
      {"command_layout", "u8 command id, then the command's arguments in order"},
      {"ack_layout", Json::array({Json{{"name", "command_sequence"}, {"type", "u32"}}, Json{{"name", "command"}, {"type", "u8"}},
                                  Json{{"name", "reason"}, {"type", "u8"}, {"note", "refusals[].code"}}})},
      {"types", type_sizes()}};
  d["commands"] = commands();
  d["refusals"] = refusals();
  d["telemetry"] = telemetry();
  d["telemetry_rate"] = "--telemetry-rate HZ of freefloat-fw (default 50 Hz; 1000: every 1 ms record)";
  d["modes"] = modes;
  d["sources"] = sources;
  d["faults"] = faults();
  d["command_events"] = command_events();
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli("freefloat-dictionary: the controller's command, telemetry and event dictionary as JSON");
  std::string out;
  cli.add_option("--out", out, "write it to FILE (default: standard output)");
  CLI11_PARSE(cli, argc, argv);
  const std::string text = dictionary().dump(2) + "\n";
  if (out.empty()) {
    std::cout << text;
    return 0;
  }
  std::ofstream f(out);
  f << text;
  f.close();
  if (!f) {
    std::fprintf(stderr, "freefloat-dictionary: error: %s: cannot be written\n", out.c_str());
    return 1;
  }
  return 0;
}

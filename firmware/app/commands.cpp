#include "ff/firmware/app/commands.hpp"

namespace ff::app {

const char* to_string(CommandId c) {
  switch (c) {
#define FF_COMMAND_NAME(e, id, name, doc) \
  case CommandId::e: return name;
    FF_COMMANDS(FF_COMMAND_NAME)
#undef FF_COMMAND_NAME
    case CommandId::kNone: break;
  }
  return "unknown";
}

const char* to_string(Refusal r) {
  switch (r) {
#define FF_REFUSAL_NAME(e, code, name, doc) \
  case Refusal::e: return name;
    FF_COMMAND_REFUSALS(FF_REFUSAL_NAME)
#undef FF_REFUSAL_NAME
  }
  return "unknown";
}

const char* to_string(CommandEventKind k) {
  switch (k) {
#define FF_COMMAND_EVENT_NAME(e, code, name, severity, doc) \
  case CommandEventKind::e: return name;
    FF_COMMAND_EVENTS(FF_COMMAND_EVENT_NAME)
#undef FF_COMMAND_EVENT_NAME
  }
  return "unknown";
}

const char* to_string(CommandSource s) {
  switch (s) {
    case CommandSource::kScenario: return "scenario";
    case CommandSource::kBus: return "bus";
    case CommandSource::kGround: return "ground";
    case CommandSource::kCount: break;
  }
  return "unknown";
}

}  // namespace ff::app

// The configuration file's YAML reading (map_reader.h).
#include "config/map_reader.h"

namespace saccade::daemon {

[[noreturn]] void fail(const Ctx& ctx, const YAML::Mark& mark, const std::string& field, const std::string& what) {
  std::ostringstream os;
  os << ctx.name;
  if (mark.line >= 0) os << ":" << mark.line + 1 << ":" << mark.column + 1;
  os << ": " << (field.empty() ? std::string("(top level)") : field) << ": " << what;
  throw ConfigError(os.str());
}

std::string typeName(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Scalar:
      return "the scalar '" + n.Scalar() + "'";
    case YAML::NodeType::Null:
      return "null";
    default:
      return "undefined";
  }
}

}  // namespace saccade::daemon

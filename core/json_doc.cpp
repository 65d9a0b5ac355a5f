// Reading and parsing a JSON scene or views file (core/json_doc.h).
#include "core/json_doc.h"

#include <cerrno>
#include <fstream>
#include <sstream>

namespace radray::json {

const char* describeType(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return "boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      return "integer";
    case Json::value_t::number_float:
      return "number";
    case Json::value_t::string:
      return "string";
    case Json::value_t::array:
      return "array";
    case Json::value_t::object:
      return "object";
    default:
      return "binary";
  }
}

namespace {

/// nlohmann's message without "[json.exception.x.n] " and its own "parse error at line
/// l, column c: " (the location is ours).
std::string nlohmannReason(const std::string& what) {
  std::string r = what;
  if (!r.empty() && r[0] == '[') {
    const size_t close = r.find("] ");
    if (close != std::string::npos) r = r.substr(close + 2);
  }
  if (r.rfind("parse error", 0) == 0) {
    const size_t colon = r.find(": ");
    if (colon != std::string::npos) r = r.substr(colon + 2);
  }
  // Drop "; last read: '...'": nlohmann's token buffer is not reset between tokens, so it
  // often quotes text before the fault; the location says where the fault is.
  const size_t lastRead = r.find("; last read: '");
  if (lastRead != std::string::npos) {
    const size_t expected = r.find("'; expected ", lastRead + 14);
    const size_t end = expected != std::string::npos ? expected : r.rfind('\'');
    r.erase(lastRead,
            end == std::string::npos || end < lastRead + 14 ? std::string::npos : end + 1 - lastRead);
  }
  return r;
}

}  // namespace

std::string readSceneFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw SceneError(SourceLoc{path}, "cannot read scene file '" + path + "': it is a directory", path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw SceneError(SourceLoc{path}, "cannot read scene file '" + path + "': " + std::strerror(errno), path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw SceneError(SourceLoc{path}, "cannot read scene file '" + path + "': read failed", path);
  return ss.str();
}

Json parseDocument(Doc& doc) {
  const std::string& path = doc.file();
  Json root;
  try {
    root = Json::parse(doc.text(), nullptr, true, true);
  } catch (const Json::parse_error& e) {
    const std::string what = e.what();
    const std::string reason = nlohmannReason(what);
    const size_t offset = parseErrorOffset(doc.text(), e.byte > 0 ? e.byte - 1 : 0,
                                           what.find("; last read: '") != std::string::npos);
    throw SceneError(doc.lines().locate(path, offset), "invalid JSON: " + reason);
  } catch (const Json::exception& e) {
    // A number that overflows a double (1e999): nlohmann gives no position; find it.
    walkPositions(doc.text(), path, doc.lines(), true);
    throw SceneError(SourceLoc{path}, "invalid JSON: " + nlohmannReason(e.what()));
  }
  doc.indexValues(root, walkPositions(doc.text(), path, doc.lines(), false));
  return root;
}

}  // namespace radray::json

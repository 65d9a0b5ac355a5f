#include "radray/error.h"

namespace radray {

std::string SourceLoc::str() const {
  std::string s = file.empty() ? std::string("<scene>") : file;
  if (line > 0) {
    s.append(":").append(std::to_string(line));
    if (column > 0) s.append(":").append(std::to_string(column));
  }
  return s;
}

SceneError::SceneError(SourceLoc loc, std::string message, std::string text)
    : Error(loc.str() + ": error: " + message),
      mLoc(std::move(loc)),
      mMessage(std::move(message)),
      mText(std::move(text)) {}

}  // namespace radray

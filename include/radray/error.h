// radray's exceptions: the library never prints and never exits; it throws these.
#pragma once

#include <stdexcept>
#include <string>

namespace radray {

/// Where an entity of a scene came from: a file and a 1-based line and column
/// (0 when unknown, e.g. for entities made by a program).
struct SourceLoc {
  std::string file;
  int line = 0;
  int column = 0;

  /// "file:line:column", dropping the parts that are unknown.
  std::string str() const;
};

/// Any failure of the library that is not a scene's fault (I/O, limits, bugs in use).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// The observer asked to stop (its progress() returned false).
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

/// A malformed or inconsistent scene. what() is "file:line:column: error: message".
class SceneError : public Error {
 public:
  SceneError(SourceLoc loc, std::string message, std::string text = {});

  const SourceLoc& loc() const { return mLoc; }
  /// The message without the location prefix.
  const std::string& message() const { return mMessage; }
  /// The offending text (a key, a value), when there is one.
  const std::string& text() const { return mText; }

 private:
  SourceLoc mLoc;
  std::string mMessage;
  std::string mText;
};

}  // namespace radray

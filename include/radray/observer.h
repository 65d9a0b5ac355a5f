// How the library reports progress and diagnostics: it never prints itself.
#pragma once

#include <string>

namespace radray {

enum class Severity { Info, Warning, Error };

/// Implemented by the embedding program. Calls are serialized by the library (never
/// two at once), but may come from any thread.
class Observer {
 public:
  virtual ~Observer() = default;
  /// `fraction` in [0, 1] of `stage` ("load", "prepare", "render", ...). Returning
  /// false cancels the work: the library then throws radray::Cancelled.
  virtual bool progress(const std::string& stage, double fraction) { return true; }
  /// A finding worth telling the user (a scene warning, a non-finite sample).
  virtual void diagnostic(Severity severity, const std::string& message) {}
};

}  // namespace radray

// Text helpers shared by the loaders and the command line (core/text.h).
#include "core/text.h"

#include <algorithm>
#include <charconv>

namespace radray {

std::string quote(std::string_view s) {
  std::string q;
  q.reserve(s.size() + 2);
  q.push_back('\'');
  q.append(s);
  q.push_back('\'');
  return q;
}

std::string joinList(const std::vector<std::string>& items) {
  std::string s;
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) s += ", ";
    s += items[i];
  }
  return s;
}

std::string joinSorted(std::vector<std::string> items) {
  std::sort(items.begin(), items.end());
  items.erase(std::unique(items.begin(), items.end()), items.end());
  if (items.empty()) return "(none)";
  return joinList(items);
}

std::string formatNumber(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string unknownName(std::string_view what, std::string_view name, std::string_view validWhat,
                        std::vector<std::string> valid, NameOrder order) {
  std::string s = "unknown ";
  s.append(what);
  s += " ";
  s += quote(name);
  s += "; valid ";
  s.append(validWhat);
  s += ": ";
  s += order == NameOrder::Sorted ? joinSorted(std::move(valid)) : joinList(valid);
  return s;
}

}  // namespace radray

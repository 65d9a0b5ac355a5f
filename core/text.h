// Text helpers shared by the loaders and the command line: quoting, joining lists of
// names, number formatting, and the one "unknown name; valid names: ..." message.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace radray {

/// `s` in single quotes: how messages quote a name or a value.
std::string quote(std::string_view s);

/// The items in their order, separated by ", ".
std::string joinList(const std::vector<std::string>& items);

/// The items sorted, each once, separated by ", "; "(none)" when there are none.
std::string joinSorted(std::vector<std::string> items);

/// The shortest text that reads back as `v` (std::to_chars): 0.5, 1e+30, 3.
std::string formatNumber(double v);

/// How unknownName lists the valid names.
enum class NameOrder {
  Sorted,   ///< sorted, each once (joinSorted)
  AsGiven,  ///< in the order given, e.g. methods from the default down (joinList)
};

/// "unknown <what> '<name>'; valid <validWhat>: <valid>", e.g. unknownName("shape type",
/// "cube", "types", {...}) -> "unknown shape type 'cube'; valid types: box, disk".
std::string unknownName(std::string_view what, std::string_view name, std::string_view validWhat,
                        std::vector<std::string> valid, NameOrder order = NameOrder::Sorted);

}  // namespace radray

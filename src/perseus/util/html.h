// Text for HTML pages (the run's report.html, the map viewer's map.html).
#pragma once

#include <string>

namespace perseus {

// `text` with &, <, > and " escaped for HTML (element text and quoted attribute values).
inline std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace perseus

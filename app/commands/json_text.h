// Two pieces of the commands' JSON output, in one place: a number (null when not finite, 17
// significant digits so that a double reads back bit for bit) and a quoted, escaped string.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <string>

namespace gs {

inline std::string jsonNum(double v) { return std::isfinite(v) ? fmt::format("{:.17g}", v) : "null"; }

inline std::string jsonString(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\', o += c;
        else if (c == '\n') o += "\\n";
        else if (static_cast<unsigned char>(c) < 0x20) o += fmt::format("\\u{:04x}", c);
        else o += c;
    }
    return o + "\"";
}

} // namespace gs

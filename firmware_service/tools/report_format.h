// canopy-report's printf-style formatting into a std::string, for the
// summary's table rows and the plots' titles and labels.
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>

namespace canopy::report {

// At most 511 characters (a summary line or a plot title).
[[gnu::format(printf, 1, 2)]] inline std::string format(const char* fmt, ...) {
    char line[512];
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(line, sizeof(line), fmt, args);
    va_end(args);
    return line;
}

}  // namespace canopy::report

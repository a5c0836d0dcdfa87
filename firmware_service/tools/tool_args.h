// Command-line plumbing shared by canopy-record and canopy-replay: the exit
// codes, walking argv, whole-number option values, the usage message and
// the catch of last resort around main.
#pragma once

#include <cstdio>
#include <exception>
#include <optional>
#include <string>

namespace canopy::tools {

inline constexpr int kExitOk = 0;
inline constexpr int kExitData = 1;   // reading the input or writing the output failed
inline constexpr int kExitUsage = 2;  // a bad command line

// argv[1..], one argument at a time; an option's value is the argument after it.
class ArgCursor {
  public:
    ArgCursor(int argc, char** argv) : argc_(argc), argv_(argv) {}
    // Moves to the next argument; false when there is none.
    bool next() { return ++index_ < argc_; }
    std::string current() const { return argv_[index_]; }
    // True when an argument follows the current one.
    bool hasValue() const { return index_ + 1 < argc_; }
    // Moves to the argument after the current one and returns it.
    const char* takeValue() { return argv_[++index_]; }

  private:
    int argc_;
    char** argv_;
    int index_ = 0;
};

// `text` as a whole number (std::stoi rules), or nullopt when it is not one.
inline std::optional<int> parseWholeNumber(const char* text) {
    try {
        return std::stoi(text);
    } catch (...) {
        return std::nullopt;
    }
}

inline std::string unknownArgument(const std::string& arg) {
    return "unknown or incomplete argument '" + arg + "'";
}

// Prints "<tool>: <why>" (unless `why` is empty), then `synopsis`, to stderr.
inline int usageError(const char* tool, const std::string& why, const char* synopsis) {
    if (!why.empty()) std::fprintf(stderr, "%s: %s\n", tool, why.c_str());
    std::fputs(synopsis, stderr);
    return kExitUsage;
}

// Runs main's body: an exception that escapes it is printed as
// "<tool>: <what>" and exits with kExitData.
template <typename Body>
int runMain(const char* tool, Body&& body) {
    try {
        return body();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", tool, e.what());
        return kExitData;
    }
}

}  // namespace canopy::tools

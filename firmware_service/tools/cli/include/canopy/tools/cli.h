// Command-line plumbing shared by every Canopy tool: one CLI11 parser
// (Debian libcli11-dev) with the project's exit codes, the tool's own usage
// synopsis, --help and --version, and the catch of last resort around main.
//
//   canopy::tools::CommandLine cli("canopy-x", "usage: canopy-x --input SEQ\n", "What it does.");
//   cli.app().add_option("--input", input, "the sequence");
//   if (auto exit = cli.parse(argc, argv)) return *exit;
//
// --help prints the synopsis, the description and the option list to stdout
// and exits 0; --version prints "<tool> <project version>" and exits 0; a
// bad command line prints "<tool>: <why>" and the synopsis to stderr and
// exits kExitUsage. An option given twice keeps its last value, as the
// hand-written parsers this replaces did.
#pragma once

#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "canopy/tools/version.h"

namespace canopy::tools {

inline constexpr int kExitOk = 0;
inline constexpr int kExitData = 1;   // reading the input or writing the output failed
inline constexpr int kExitUsage = 2;  // a bad command line

// An option check: the value must not be empty (`--output ""`).
inline const CLI::Validator kNonEmpty(
    [](const std::string& value) { return value.empty() ? std::string("must not be empty") : ""; },
    "", "NON-EMPTY");

// An option check for unsigned options: digits only. CLI11 2.1 reads "-3"
// into an unsigned as 2^64 - 3.
inline const CLI::Validator kUnsigned(
    [](const std::string& value) {
        const bool digits =
            !value.empty() && value.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "expected a whole number >= 0, got '" + value + "'";
    },
    "", "UINT");

namespace detail {

// CLI11's help with the tool's synopsis and description in place of the
// generated "Usage: tool [OPTIONS]" line.
class SynopsisFormatter : public CLI::Formatter {
  public:
    explicit SynopsisFormatter(std::string text) : text_(std::move(text)) {}
    std::string make_usage(const CLI::App* /*app*/, std::string /*name*/) const override {
        return text_;
    }

  private:
    std::string text_;
};

}  // namespace detail

// One tool's command line: its CLI11 app and the usage message.
class CommandLine {
  public:
    // `synopsis`: the usage lines, each ending in '\n', the first "usage: <tool> ...".
    // `description`: what the tool does, shown under the synopsis by --help.
    CommandLine(std::string tool, std::string synopsis, const std::string& description = {})
        : tool_(std::move(tool)), synopsis_(std::move(synopsis)), app_("", tool_) {
        app_.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        app_.set_help_flag("-h,--help", "print this help and exit");
        app_.set_version_flag("--version", tool_ + " " + kVersion, "print the version and exit");
        app_.formatter(std::make_shared<detail::SynopsisFormatter>(
            description.empty() ? synopsis_ : synopsis_ + "\n" + description + "\n"));
    }

    CLI::App& app() { return app_; }
    const std::string& tool() const { return tool_; }

    // Parses argv. nullopt: run the tool; otherwise the exit code to return
    // (kExitOk after --help or --version, kExitUsage after a bad command line).
    std::optional<int> parse(int argc, const char* const* argv) {
        try {
            app_.parse(argc, argv);
            return std::nullopt;
        } catch (const CLI::CallForHelp&) {
            std::fputs(app_.help().c_str(), stdout);
            return kExitOk;
        } catch (const CLI::CallForVersion& e) {
            std::printf("%s\n", e.what());
            return kExitOk;
        } catch (const CLI::ParseError& e) {
            // CLI11 checks required options before unknown ones; an unknown
            // option is the better message ("--input is required" hides a typo).
            const std::vector<std::string> unknown = app_.remaining();
            return usageError(unknown.empty() ? e.what() : CLI::ExtrasError(unknown).what());
        }
    }

    // Prints "<tool>: <why>" (unless `why` is empty), then the synopsis, to
    // stderr; returns kExitUsage.
    int usageError(const std::string& why) const {
        if (!why.empty()) std::fprintf(stderr, "%s: %s\n", tool_.c_str(), why.c_str());
        std::fputs(synopsis_.c_str(), stderr);
        return kExitUsage;
    }

  private:
    std::string tool_;
    std::string synopsis_;
    CLI::App app_;
};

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

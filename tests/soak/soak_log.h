// canopy-soak's clock and log: soak time (seconds on the steady clock since
// the soak started) and OUT/soak-log.jsonl (canopy-soak-log/1, one JSON
// record a line, written by every part of the soak).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

namespace canopy::soak {

using Json = nlohmann::ordered_json;

inline constexpr const char* kLogSchema = "canopy-soak-log/1";
inline constexpr double kNsPerS = 1e9;
inline constexpr double kMsPerS = 1e3;

// Soak time 0 is start(): after the (slow) set-up, before the first daemon start.
class SoakClock {
  public:
    void start();
    double nowS() const { return steadyS() - mono0S_; }
    double mono0S() const { return mono0S_; }
    int64_t realtime0Ns() const { return rt0Ns_; }
    // A CLOCK_REALTIME stamp (ns) in soak time.
    double realtimeToSoakS(int64_t rtNs) const {
        return static_cast<double>(rtNs - rt0Ns_) / kNsPerS;
    }
    static double steadyS();

  private:
    double mono0S_ = 0;
    int64_t rt0Ns_ = 0;
};

// One JSON object a line, flushed at once (a killed soak keeps its log);
// any thread.
class SoakLog {
  public:
    bool open(const std::filesystem::path& file);
    void write(const Json& record);

  private:
    std::mutex mutex_;
    std::ofstream out_;
};

// "2026-12-13T12:00:00Z".
std::string utcNow();
// Seconds and milliseconds in the log: to the millisecond.
double round3(double v);

}  // namespace canopy::soak

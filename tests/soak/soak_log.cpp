// canopy-soak's clock and log (soak_log.h).
#include "soak_log.h"

#include <chrono>
#include <cmath>
#include <ctime>

namespace canopy::soak {

double SoakClock::steadyS() {
    const auto ns = std::chrono::steady_clock::now().time_since_epoch();
    return std::chrono::duration<double>(ns).count();
}

void SoakClock::start() {
    mono0S_ = steadyS();
    rt0Ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
                 std::chrono::system_clock::now().time_since_epoch())
                 .count();
}

bool SoakLog::open(const std::filesystem::path& file) {
    out_.open(file, std::ios::trunc);
    return out_.good();
}

void SoakLog::write(const Json& record) {
    std::lock_guard<std::mutex> lock(mutex_);
    out_ << record.dump() << '\n';
    out_.flush();
}

std::string utcNow() {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char text[32];
    std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
    return text;
}

double round3(double v) {
    return std::round(v * kMsPerS) / kMsPerS;
}

}  // namespace canopy::soak

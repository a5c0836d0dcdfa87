// Structured journal lines (issue 19): every event kind has its own
// MESSAGE_ID in the catalog, and canopyd under systemd (stderr connected to
// the journal, $JOURNAL_STREAM) sends its lines over journald's native
// protocol with SENSOR_ID, STAGE, FAULT and MESSAGE_ID fields. The
// integration test plays journald: a real datagram socket at journald's
// path, when no journald runs on this machine.
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <gtest/gtest.h>

#include <cctype>
#include <set>

#include "canopy/service/log_events.h"
#include "canopy/test/dds_domains.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

using service::kLogEvents;
using service::LogEvent;
using service::logEventInfo;

constexpr int64_t kSecondNs = 1'000'000'000;
constexpr uint32_t kSensorId = 42;
constexpr uint32_t kDomain = canopy::test::domain::kJournal;
constexpr size_t kIdHexDigits = 32;
constexpr const char* kJournalSocket = "/run/systemd/journal/socket";

bool isLowerHex(const std::string& s) {
    for (char c : s) {
        if (!std::isxdigit(static_cast<unsigned char>(c)) ||
            std::isupper(static_cast<unsigned char>(c)))
            return false;
    }
    return true;
}

TEST(JournalCatalog, EveryEventHasItsOwnIdAndEntry) {
    std::set<std::string> ids;
    std::set<std::string> names;
    const std::string catalog = service::journalCatalog();
    for (const auto& e : kLogEvents) {
        const std::string id = e.messageId;
        EXPECT_EQ(id.size(), kIdHexDigits) << e.name;
        EXPECT_TRUE(isLowerHex(id)) << e.name;
        EXPECT_TRUE(ids.insert(id).second) << "duplicate id " << id;
        EXPECT_TRUE(names.insert(e.name).second) << "duplicate name " << e.name;
        EXPECT_NE(catalog.find("-- " + id + "\nSubject: " + e.subject + "\n"), std::string::npos)
            << e.name;
    }
}

TEST(JournalFields, ALineCarriesSensorStageFaultAndMessageId) {
    const auto& lost = logEventInfo(LogEvent::kCameraLost);
    const auto sut = service::journalFields(LogLevel::kWarning, "canopyd", "camera lost",
                                            {lost.messageId, "capture", lost.name}, kSensorId);
    const std::set<std::string> fields(sut.begin(), sut.end());
    for (const std::string& expected : std::vector<std::string>{
             "MESSAGE=canopyd: camera lost", "PRIORITY=4", "CANOPY_CATEGORY=canopyd",
             "SENSOR_ID=42", std::string("MESSAGE_ID=") + lost.messageId,
             std::string("STAGE=capture"), std::string("FAULT=camera_lost")}) {
        EXPECT_EQ(fields.count(expected), 1u) << expected;
    }
}

TEST(JournalFields, AbsentFieldsAreLeftOut) {
    const auto sut = service::journalFields(LogLevel::kInfo, "dds", "note", {}, 0);
    for (const auto& f : sut) {
        EXPECT_NE(f.rfind("MESSAGE_ID=", 0), 0u) << f;
        EXPECT_NE(f.rfind("STAGE=", 0), 0u) << f;
        EXPECT_NE(f.rfind("FAULT=", 0), 0u) << f;
    }
}

// journald's side of the native protocol: one datagram per line, fields
// "KEY=value\n" (values with a newline are length-prefixed binary).
class FakeJournald {
  public:
    FakeJournald() {
        std::filesystem::create_directories(std::filesystem::path(kJournalSocket).parent_path());
        fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strncpy(addr.sun_path, kJournalSocket, sizeof(addr.sun_path) - 1);
        bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
    }
    ~FakeJournald() {
        close(fd_);
        std::filesystem::remove(kJournalSocket);
    }
    bool bound() const { return bound_; }

    // Entries (field -> value) received until `untilNs`, or until one has
    // MESSAGE_ID=`stopAt`.
    void receiveUntil(int64_t untilNs, const std::string& stopAt) {
        for (int64_t left = untilNs - steadyNowNs(); left > 0; left = untilNs - steadyNowNs()) {
            pollfd pfd{fd_, POLLIN, 0};
            if (poll(&pfd, 1, static_cast<int>(left / 1'000'000) + 1) <= 0) continue;
            std::string buf(1 << 16, '\0');
            const ssize_t n = recv(fd_, buf.data(), buf.size(), 0);
            if (n <= 0) continue;
            buf.resize(static_cast<size_t>(n));
            entries_.push_back(parse(buf));
            if (entries_.back()["MESSAGE_ID"] == stopAt) return;
        }
    }
    const std::vector<std::map<std::string, std::string>>& entries() const { return entries_; }
    std::optional<std::map<std::string, std::string>> withId(const std::string& id) const {
        for (const auto& e : entries_) {
            if (auto it = e.find("MESSAGE_ID"); it != e.end() && it->second == id) return e;
        }
        return std::nullopt;
    }

  private:
    static std::map<std::string, std::string> parse(const std::string& d) {
        std::map<std::string, std::string> out;
        size_t at = 0;
        while (at < d.size()) {
            const size_t eol = d.find('\n', at);
            const size_t eq = d.find('=', at);
            if (eq != std::string::npos && eq < eol) {
                out[d.substr(at, eq - at)] = d.substr(eq + 1, eol - eq - 1);
                at = eol + 1;
                continue;
            }
            // KEY\n<le64 length><value>\n
            const std::string key = d.substr(at, eol - at);
            uint64_t len = 0;
            std::memcpy(&len, d.data() + eol + 1, sizeof(len));
            out[key] = d.substr(eol + 1 + sizeof(len), len);
            at = eol + 1 + sizeof(len) + len + 1;
        }
        return out;
    }

    int fd_ = -1;
    bool bound_ = false;
    std::vector<std::map<std::string, std::string>> entries_;
};

TEST(JournalIntegration, DaemonUnderSystemdSendsStructuredEvents) {
    if (std::filesystem::exists(kJournalSocket)) {
        GTEST_SKIP() << "a journald runs here; not replacing its socket";
    }
    useLoopbackDds();
    TempDir dir;
    FakeJournald journald;
    ASSERT_TRUE(journald.bound()) << std::strerror(errno);
    std::string config = replayDaemonConfig(dir.path() / "state", kDomain);
    config.insert(config.find("[service]\n") + 10, "sensor_id = 42\n");
    writeFile(dir.path() / "canopyd.toml", config);
    // systemd connects stderr to the journal and names it in JOURNAL_STREAM.
    const auto logFile = dir.path() / "stderr.log";
    writeFile(logFile, "");
    struct stat st {};
    ASSERT_EQ(stat(logFile.c_str(), &st), 0);
    const std::string stream = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    ChildProcess sut({binPath("canopyd"), "--config", (dir.path() / "canopyd.toml").string()},
                     {{"JOURNAL_STREAM", stream}}, logFile);
    ASSERT_TRUE(sut.spawned());

    journald.receiveUntil(steadyNowNs() + 30 * kSecondNs, logEventInfo(LogEvent::kReady).messageId);
    sut.signal(SIGUSR2);
    journald.receiveUntil(steadyNowNs() + 10 * kSecondNs,
                          logEventInfo(LogEvent::kSignalIgnored).messageId);
    sut.signal(SIGTERM);
    journald.receiveUntil(steadyNowNs() + 30 * kSecondNs,
                          logEventInfo(LogEvent::kReportWritten).messageId);
    EXPECT_EQ(sut.waitExit(30 * kSecondNs), 0) << sut.log();

    const auto ready = journald.withId(logEventInfo(LogEvent::kReady).messageId);
    ASSERT_TRUE(ready) << sut.log();
    EXPECT_EQ(ready->at("SENSOR_ID"), "42");
    EXPECT_EQ(ready->at("PRIORITY"), "6");
    EXPECT_NE(ready->at("MESSAGE").find("ready: source=replay"), std::string::npos);
    const auto ignored = journald.withId(logEventInfo(LogEvent::kSignalIgnored).messageId);
    ASSERT_TRUE(ignored) << sut.log();
    EXPECT_NE(ignored->at("MESSAGE").find("signal 12"), std::string::npos)
        << ignored->at("MESSAGE");
    EXPECT_TRUE(journald.withId(logEventInfo(LogEvent::kStopping).messageId));
    EXPECT_TRUE(journald.withId(logEventInfo(LogEvent::kReportWritten).messageId));
    // Nothing went to stderr instead: every line reached the journal.
    EXPECT_EQ(sut.log().find("<6>canopyd: ready"), std::string::npos) << sut.log();
}

}  // namespace
}  // namespace canopy::test

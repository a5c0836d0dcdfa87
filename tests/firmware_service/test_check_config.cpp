// `canopyd --check-config` against the daemon itself (issue 19): for every
// bad input an operator met, the check refuses it with a message naming
// what is wrong, and the daemon refuses it the same way at start-up
// (exit 1, no READY=1, no crash); a config the check accepts starts and
// stops cleanly. Real canopyd processes, a real NOTIFY_SOCKET, real Cyclone
// DDS on loopback, the fixture's replay sequence.
#include <sys/stat.h>

#include <gtest/gtest.h>

#include "canopy/test/dds_domains.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

constexpr int64_t kSecondNs = 1'000'000'000;
constexpr int64_t kCheckTimeoutNs = 30 * kSecondNs;
constexpr int64_t kReadyTimeoutNs = 30 * kSecondNs;
constexpr int kExitOk = 0;
constexpr int kExitRefused = 1;
constexpr uint32_t kDomain = canopy::test::domain::kCheckConfig;

struct Outcome {
    int exitCode = -1;
    bool ready = false;
    std::string log;
};

class CheckConfigParity : public ::testing::Test {
  protected:
    void SetUp() override { useLoopbackDds(); }

    std::filesystem::path write(const std::string& name, const std::string& text) {
        const auto path = dir_.path() / name;
        writeFile(path, text);
        return path;
    }
    std::filesystem::path replayConfig(const std::string& extra) {
        return write("canopyd.toml", replayDaemonConfig(dir_.path() / "state", kDomain, extra));
    }
    // The same with `lines` added to its [dds] table.
    std::filesystem::path replayConfigWithDds(const std::string& lines) {
        std::string config = replayDaemonConfig(dir_.path() / "state", kDomain);
        const std::string table = "[dds]\n";
        config.insert(config.find(table) + table.size(), lines);
        return write("canopyd.toml", config);
    }

    Outcome check(const std::filesystem::path& config, const std::vector<std::string>& flags = {},
                  const std::map<std::string, std::string>& env = {}) {
        std::vector<std::string> argv{binPath("canopyd"), "--check-config", config.string()};
        argv.insert(argv.end(), flags.begin(), flags.end());
        ChildProcess sut(argv, env, dir_.path() / "check.log");
        Outcome o;
        o.exitCode = sut.waitExit(kCheckTimeoutNs);
        o.log = sut.log();
        return o;
    }

    // Runs the daemon until READY=1 (then SIGTERM) or until it exits.
    Outcome run(const std::filesystem::path& config, const std::vector<std::string>& flags = {},
                std::map<std::string, std::string> env = {}) {
        NotifyListener notify(dir_.path() / "notify.sock");
        EXPECT_TRUE(notify.bound());
        env["NOTIFY_SOCKET"] = notify.path().string();
        std::vector<std::string> argv{binPath("canopyd"), "--config", config.string()};
        argv.insert(argv.end(), flags.begin(), flags.end());
        ChildProcess sut(argv, env, dir_.path() / "daemon.log");
        Outcome o;
        const int64_t until = steadyNowNs() + kReadyTimeoutNs;
        while (!o.ready && sut.running() && steadyNowNs() < until) {
            o.ready = notify.waitFor("READY=1", kSecondNs / 10).has_value();
        }
        if (o.ready) sut.signal(SIGTERM);
        o.exitCode = sut.waitExit(kReadyTimeoutNs);
        o.log = sut.log();
        return o;
    }

    // The check refuses with `why` in its message, and so does the daemon.
    void expectBothRefuse(const std::filesystem::path& config, const std::string& why,
                          const std::vector<std::string>& flags = {},
                          const std::map<std::string, std::string>& env = {}) {
        const Outcome checked = check(config, flags, env);
        EXPECT_EQ(checked.exitCode, kExitRefused) << checked.log;
        EXPECT_NE(checked.log.find(why), std::string::npos) << checked.log;
        const Outcome daemon = run(config, flags, env);
        EXPECT_EQ(daemon.exitCode, kExitRefused) << daemon.log;
        EXPECT_FALSE(daemon.ready) << daemon.log;
        EXPECT_NE(daemon.log.find(why), std::string::npos) << daemon.log;
    }

    void expectBothAccept(const std::filesystem::path& config,
                          const std::vector<std::string>& flags = {}) {
        const Outcome checked = check(config, flags);
        EXPECT_EQ(checked.exitCode, kExitOk) << checked.log;
        const Outcome daemon = run(config, flags);
        EXPECT_TRUE(daemon.ready) << daemon.log;
        EXPECT_EQ(daemon.exitCode, kExitOk) << daemon.log;
    }

    // A copy of the fixture sequence with one sequence.yaml line replaced.
    std::filesystem::path sequenceWith(const std::string& key, const std::string& value) {
        const auto copy = dir_.path() / "seq";
        std::filesystem::copy(testSequence(), copy, std::filesystem::copy_options::recursive);
        std::string yaml = readFile(copy / "sequence.yaml");
        const size_t at = yaml.find("\n" + key + ":");
        EXPECT_NE(at, std::string::npos) << key;
        const size_t end = yaml.find('\n', at + 1);
        yaml.replace(at + 1, end - at - 1, key + ": " + value);
        writeFile(copy / "sequence.yaml", yaml);
        return copy;
    }

    TempDir dir_;
};

TEST_F(CheckConfigParity, AGoodConfigPassesAndStarts) {
    expectBothAccept(replayConfig(""));
}

TEST_F(CheckConfigParity, EmptyAndCommentOnlyFilesNameTheMissingSequence) {
    const std::vector<std::string> stateDir{"--state-dir", (dir_.path() / "state").string()};
    expectBothRefuse(write("empty.toml", ""), "source.replay.path", stateDir);
    expectBothRefuse(write("comments.toml", "# nothing but a comment\n"), "source.replay.path",
                     stateDir);
}

TEST_F(CheckConfigParity, ConfigThatIsNotARegularFileIsRefusedWithoutBlocking) {
    const auto fifo = dir_.path() / "fifo.toml";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    expectBothRefuse(fifo, "is a FIFO, must be a regular file");
    expectBothRefuse("/dev/null", "is a character device");
    expectBothRefuse("/dev/zero", "is a character device");
    expectBothRefuse(dir_.path(), "is a directory");
}

TEST_F(CheckConfigParity, OversizedConfigFileIsRefused) {
    constexpr size_t kTwoMiB = 2 << 20;
    const std::string comment = "# " + std::string(kTwoMiB, 'x') + "\n";
    expectBothRefuse(write("huge.toml", comment), "-byte limit");
}

TEST_F(CheckConfigParity, GridOverTheWireCapacityIsRefused) {
    expectBothRefuse(replayConfig("[perception.grid]\ncell_m = 0.05\n"),
                     "more than the 40000 a TerrainMap sample carries");
}

TEST_F(CheckConfigParity, DdsNamesTheWireOrRos2WouldRefuse) {
    constexpr size_t kOverLongFrameId = 40;
    expectBothRefuse(
        replayConfigWithDds("frame_id = \"" + std::string(kOverLongFrameId, 'f') + "\"\n"),
        "dds.frame_id");
    expectBothRefuse(replayConfigWithDds("frame_id = \"base link\"\n"), "dds.frame_id");
    expectBothRefuse(replayConfigWithDds("topic_prefix = \"bad prefix\"\n"), "dds.topic_prefix");
    expectBothRefuse(replayConfigWithDds("topic_prefix = \"canopy//x\"\n"), "must not hold '//'");
}

TEST_F(CheckConfigParity, FrameIdsAreNotTopicNames) {
    // TF frame ids often hold '-' and '.', which topic names may not.
    expectBothAccept(replayConfigWithDds("frame_id = \"camera-head.1\"\n"));
}

TEST_F(CheckConfigParity, PerceptionRulesBeyondSingleKeyRanges) {
    expectBothRefuse(replayConfig("[perception.ground]\nprofile_window_rows = 10\n"),
                     "profile_window_rows");
    expectBothRefuse(
        replayConfig("[perception.trunk]\nmin_diameter_m = 2.0\nmax_diameter_m = 1.0\n"),
        "min_diameter_m");
}

TEST_F(CheckConfigParity, TestKeysNeedTheFlag) {
    const auto config = replayConfig("[test]\nstall_frame = 1000000\nstall_ms = 1\n");
    expectBothRefuse(config, "--allow-test-keys");
    expectBothAccept(config, {kAllowTestKeysFlag});
}

TEST_F(CheckConfigParity, UnusableStateDirIsAStartUpError) {
    const auto file = write("not-a-dir", "x");
    const auto config = write("canopyd.toml", replayDaemonConfig(file / "state", kDomain));
    expectBothRefuse(config, "cannot create state directory");
}

TEST_F(CheckConfigParity, SecurityWithTopicDiscoveryEndpointsIsRefused) {
    const auto xml = write("cyclone.xml",
                           "<CycloneDDS><Domain id=\"any\"><Discovery>"
                           "<EnableTopicDiscoveryEndpoints>true</EnableTopicDiscoveryEndpoints>"
                           "</Discovery><Security><Authentication/></Security></Domain>"
                           "</CycloneDDS>");
    expectBothRefuse(replayConfig(""), "EnableTopicDiscoveryEndpoints", {},
                     {{"CYCLONEDDS_URI", "file://" + xml.string()}});
}

TEST_F(CheckConfigParity, SequenceRatesThatCannotBePacedAreRefused) {
    for (const char* fps : {"1e12", "1e-12", ".nan"}) {
        SCOPED_TRACE(fps);
        const auto seq = sequenceWith("fps", fps);
        std::string config = replayDaemonConfig(dir_.path() / "state", kDomain);
        const size_t at = config.find(testSequence());
        config.replace(at, testSequence().size(), seq.string());
        expectBothRefuse(write("canopyd.toml", config), "fps");
        std::filesystem::remove_all(seq);
    }
}

TEST_F(CheckConfigParity, CalibrationOrTimestampsThatAreNotRegularFilesAreRefused) {
    // Found by canopy-config-fuzz: both used to be read until memory ran out
    // (/dev/zero) or to block forever (a FIFO).
    expectBothRefuse(replayConfig("[perception]\ncalibration_file = \"/dev/zero\"\n"),
                     "/dev/zero: is a character device");
    const auto seq = sequenceWith("fps", "15.");
    std::filesystem::remove(seq / "timestamps.txt");
    ASSERT_EQ(mkfifo((seq / "timestamps.txt").c_str(), 0600), 0);
    std::string config = replayDaemonConfig(dir_.path() / "state", kDomain);
    config.replace(config.find(testSequence()), testSequence().size(), seq.string());
    expectBothRefuse(write("canopyd.toml", config), "timestamps.txt: is a FIFO");
}

TEST_F(CheckConfigParity, InvertedAutoExposureRegionIsRefusedForTheCamera) {
    // The real camera's settings are checked without opening it.
    const auto config = write("camera.toml",
                              "[source]\nkind = \"dc1394\"\n[source.camera]\n"
                              "ae_region_x0 = 0.8\nae_region_x1 = 0.2\n");
    const Outcome checked = check(config, {"--state-dir", (dir_.path() / "state").string()});
    EXPECT_EQ(checked.exitCode, kExitRefused) << checked.log;
    EXPECT_NE(checked.log.find("auto-exposure region"), std::string::npos) << checked.log;
}

}  // namespace
}  // namespace canopy::test

// canopy-config-fuzz: the mutation tables (docs/config.md,
// firmware_service/src/config.cpp, /work spec sequence-format.md) and the
// case writer.
#include "case_generator.h"
#include "canopy/test/dds_domains.h"

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace canopy::fuzz {
namespace fs = std::filesystem;

enum class Kind { kInt, kReal, kBool, kChoice, kText, kPath, kStateDir };
enum Flag : unsigned { kNone = 0, kOdd = 1, kMult16 = 2 };

struct KeySpec {
    const char* table;
    const char* key;
    Kind kind;
    double lo = 0;
    double hi = 0;
    unsigned flags = kNone;
    std::vector<const char*> choices = {};
};

namespace {

// Every key of docs/config.md with its documented range. Keys whose valid
// values make the daemon run long (run_duration_s, stall_ms) get a short
// valid range here; the runner SIGTERMs whatever still runs anyway.
const std::vector<KeySpec>& keyTable() {
    static const std::vector<KeySpec> keys = {
        {"service", "sensor_id", Kind::kInt, 0, 4294967295.0},
        {"service", "state_dir", Kind::kStateDir},
        {"service", "deadline_ms", Kind::kReal, 1, 10000},
        {"service", "pool_frames", Kind::kInt, 2, 64},
        {"service", "pool_results", Kind::kInt, 2, 64},
        {"service", "lock_memory", Kind::kBool},
        {"service", "status_interval_ms", Kind::kInt, 50, 60000},
        {"service", "capture_timeout_ms", Kind::kInt, 10, 60000},
        {"service", "max_miss_events", Kind::kInt, 1, 1e6},
        {"service", "run_duration_s", Kind::kReal, 0, 2},
        {"camera", "image_width", Kind::kInt, 16, 4096},
        {"camera", "image_height", Kind::kInt, 16, 4096},
        {"source", "kind", Kind::kChoice, 0, 0, kNone, {"replay", "sim", "dc1394"}},
        {"source.replay", "path", Kind::kPath},
        {"source.replay", "loop", Kind::kBool},
        {"source.replay", "pace", Kind::kChoice, 0, 0, kNone, {"realtime", "fast"}},
        {"source.replay", "prefetch_frames", Kind::kInt, 1, 64},
        {"source.replay", "max_frames", Kind::kInt, 0, 4.6e18},
        {"source.replay", "exit_at_end", Kind::kBool},
        {"source.camera", "guid", Kind::kText},
        {"source.camera", "fps", Kind::kReal, 1, 60},
        {"source.camera", "dma_buffers", Kind::kInt, 1, 64},
        {"source.camera", "polarizer_0deg_side", Kind::kChoice, 0, 0, kNone, {"left", "right"}},
        {"source.camera", "gain_db", Kind::kReal, 0, 48},
        {"source.camera", "gain_raw", Kind::kInt, -1, 4294967295.0},
        {"source.camera", "shutter_ms", Kind::kReal, 0, 1000},
        {"source.camera", "ae_target_level", Kind::kReal, 1, 254},
        {"source.camera", "ae_region_x0", Kind::kReal, 0, 1},
        {"source.camera", "ae_region_y1", Kind::kReal, 0, 1},
        {"source.camera", "backoff_max_ms", Kind::kInt, 1, 600000},
        {"source.camera", "mount_height_m", Kind::kReal, 0, 10},
        {"source.camera", "mount_pitch_deg", Kind::kReal, -90, 90},
        {"source.camera", "sim_path", Kind::kPath},
        {"source.camera", "sim_faults", Kind::kText},
        {"source.camera", "sim_max_frames", Kind::kInt, 0, 10000},
        {"perception", "calibration_file", Kind::kPath},
        {"perception.disparity",
         "algorithm",
         Kind::kChoice,
         0,
         0,
         kNone,
         {"bm", "sgbm", "sgbm3way"}},
        {"perception.disparity", "num_disparities", Kind::kInt, 16, 256, kMult16},
        {"perception.disparity", "block_size_px", Kind::kInt, 5, 31, kOdd},
        {"perception.disparity", "texture_threshold", Kind::kInt, 0, 10000},
        {"perception.disparity", "uniqueness_ratio_pct", Kind::kInt, 0, 100},
        {"perception.disparity", "lr_max_diff_px", Kind::kInt, -1, 64},
        {"perception.disparity", "speckle_window_px", Kind::kInt, 0, 10000},
        {"perception.disparity", "speckle_range_px", Kind::kInt, 0, 64},
        {"perception.disparity", "match_left_band", Kind::kBool},
        {"perception.ground", "max_height_above_ground_m", Kind::kReal, 0, 5},
        {"perception.ground", "below_ground_disparity_px", Kind::kReal, 0, 5},
        {"perception.ground", "max_slope_deviation", Kind::kReal, 0, 1},
        {"perception.ground", "ransac_iterations", Kind::kInt, 1, 100000},
        {"perception.ground", "ransac_inlier_px", Kind::kReal, 0.1, 50},
        {"perception.ground", "ransac_seed", Kind::kInt, 0, 4294967295.0},
        {"perception.ground", "min_ground_points", Kind::kInt, 2, 1e7},
        {"perception.ground", "max_obstacle_height_m", Kind::kReal, 0, 50},
        {"perception.ground", "min_inlier_disparities", Kind::kInt, 2, 256},
        {"perception.ground", "smoothing_alpha", Kind::kReal, 0, 0.99},
        {"perception.ground", "method", Kind::kChoice, 0, 0, kNone, {"ransac", "kmeans"}},
        {"perception.ground", "slope_tracking_alpha", Kind::kReal, 0, 0.99},
        {"perception.ground", "track_hold_frames", Kind::kInt, 0, 1000},
        {"perception.ground", "profile_enabled", Kind::kBool},
        {"perception.ground", "profile_search_px", Kind::kReal, 0.1, 20},
        {"perception.ground", "profile_window_rows", Kind::kInt, 1, 101, kOdd},
        {"perception.ground", "profile_min_row_support", Kind::kInt, 1, 100000},
        {"perception.ground", "foot_disparity_tol_px", Kind::kReal, 0, 5},
        {"perception.ground", "fill_enabled", Kind::kBool},
        {"perception.ground", "fill_min_sides", Kind::kInt, 1, 4},
        {"perception.ground", "fill_confidence", Kind::kInt, 0, 255},
        {"perception.ground", "fill_max_chroma_dist", Kind::kReal, 0, 255},
        {"perception.ground", "kmeans_clusters", Kind::kInt, 2, 16},
        {"perception.ground", "kmeans_iterations", Kind::kInt, 1, 100},
        {"perception.ground", "kmeans_epsilon", Kind::kReal, 0, 255},
        {"perception.ground", "kmeans_sample_step", Kind::kInt, 1, 16},
        {"perception.ground", "udisp_obstacle_count", Kind::kInt, 1, 100000},
        {"perception.trunk", "enabled", Kind::kBool},
        {"perception.trunk", "min_height_m", Kind::kReal, 0.1, 50},
        {"perception.trunk", "max_range_m", Kind::kReal, 0.5, 100},
        {"perception.trunk", "min_diameter_m", Kind::kReal, 0.01, 5},
        {"perception.trunk", "max_diameter_m", Kind::kReal, 0.02, 10},
        {"perception.trunk", "max_tilt_deg", Kind::kReal, 0, 60},
        {"perception.trunk", "join_step_fraction", Kind::kReal, 0.001, 1},
        {"perception.trunk", "fill_tolerance_fraction", Kind::kReal, 0.001, 1},
        {"perception.trunk", "refine_edges", Kind::kBool},
        {"perception.trunk", "open_to_image_sides", Kind::kBool},
        {"perception.trunk", "max_carried_frames", Kind::kInt, 0, 1000},
        {"perception.water", "enabled", Kind::kBool},
        {"perception.water", "min_polarization_ratio", Kind::kReal, 1.001, 10},
        {"perception.water", "max_texture_std", Kind::kReal, 0.1, 255},
        {"perception.water", "persistence_alpha", Kind::kReal, 0, 0.99},
        {"perception.water", "min_body_pixels", Kind::kInt, 1, 1e7},
        {"perception.water", "max_range_m", Kind::kReal, 0.1, 100},
        {"perception.water", "fill_gap_m", Kind::kReal, 0, 20},
        {"perception.water", "min_reflection_depth_m", Kind::kReal, 0.01, 10},
        {"perception.water", "window_px", Kind::kInt, 3, 15, kOdd},
        {"perception.grid", "x_min_m", Kind::kReal, -100, 100},
        {"perception.grid", "x_max_m", Kind::kReal, -100, 100},
        {"perception.grid", "y_min_m", Kind::kReal, -100, 100},
        {"perception.grid", "y_max_m", Kind::kReal, -100, 100},
        {"perception.grid", "cell_m", Kind::kReal, 0.01, 10},
        {"perception.grid", "min_obstacle_pixels", Kind::kInt, 1, 100000},
        {"perception.grid", "fill_gap_m", Kind::kReal, 0, 20},
        // Valid draws stay in the fuzzer's own domains (tests/dds_domains.cmake):
        // fuzz_semantic.short runs beside the DDS tests.
        {"dds", "domain_id", Kind::kInt, canopy::test::domain::kFuzzSemanticFirst,
         canopy::test::domain::kFuzzSemanticFirst + canopy::test::domain::kFuzzSemanticCount - 1},
        {"dds", "topic_prefix", Kind::kText},
        {"dds", "frame_id", Kind::kText},
        {"dds", "ros_grid_topic", Kind::kText},
        {"dds", "ros_obstacle_topic", Kind::kText},
        {"dds", "publish_label_image", Kind::kBool},
        {"threads.capture", "policy", Kind::kChoice, 0, 0, kNone, {"other", "fifo", "rr"}},
        {"threads.capture", "priority", Kind::kInt, 1, 99},
        {"threads.capture", "cpu", Kind::kInt, -1, 1023},
        {"threads.perception", "cpu", Kind::kInt, -1, 1023},
        {"threads.publish", "priority", Kind::kInt, 1, 99},
        {"threads.supervisor", "cpu", Kind::kInt, -1, 1023},
        {"test", "stall_frame", Kind::kInt, -1, 30},
        {"test", "stall_ms", Kind::kInt, 0, 300},
    };
    return keys;
}

std::string quote(const std::string& s) {
    std::string out = "\"";
    for (const char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
    return out + "\"";
}

std::string realText(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::ostringstream s;
    s.precision(17);
    s << v;
    std::string t = s.str();
    if (t.find_first_of(".e") == std::string::npos) t += ".0";
    return t;
}

std::string intText(double v) {
    std::ostringstream s;
    s.precision(0);
    s << std::fixed << v;
    return s.str();
}

// Values of the wrong TOML type, for any key.
const std::vector<std::string>& wrongTypes() {
    static const std::vector<std::string> v = {
        "\"four\"", "true", "4.5", "[1, 2]", "{ a = 1 }", "1979-05-27T07:32:00Z", "\"\"", "[]",
    };
    return v;
}

std::string longString(size_t n, char c) {
    return std::string(n, c);
}

}  // namespace

// ---------------------------------------------------------------- TomlDoc

TomlTable& TomlDoc::table(const std::string& name) {
    for (auto& t : tables_) {
        if (t.name == name) return t;
    }
    // Root keys come before the first table header.
    if (name.empty()) return *tables_.insert(tables_.begin(), TomlTable{name, {}});
    tables_.push_back({name, {}});
    return tables_.back();
}

void TomlDoc::set(const std::string& table, const std::string& key, const std::string& value) {
    TomlTable& t = this->table(table);
    for (auto& l : t.lines) {
        if (l.key == key) {
            l.value = value;
            return;
        }
    }
    t.lines.push_back({key, value});
}

void TomlDoc::erase(const std::string& table, const std::string& key) {
    for (auto& t : tables_) {
        if (t.name != table) continue;
        std::erase_if(t.lines, [&](const TomlLine& l) { return l.key == key; });
    }
}

void TomlDoc::eraseTable(const std::string& table) {
    std::erase_if(tables_, [&](const TomlTable& t) { return t.name == table; });
}

std::string TomlDoc::text() const {
    std::string out;
    for (const auto& t : tables_) {
        if (!t.name.empty()) out += "[" + t.name + "]\n";
        for (const auto& l : t.lines) out += l.key + " = " + l.value + "\n";
    }
    return out + raw_;
}

// ---------------------------------------------------------- CaseGenerator

CaseGenerator::CaseGenerator(uint64_t seed, uint64_t caseIndex) {
    std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                      static_cast<uint32_t>(caseIndex), static_cast<uint32_t>(caseIndex >> 32)};
    rng_.seed(seq);
}

namespace {

TomlDoc baseConfig(const CaseInputs& in) {
    TomlDoc doc;
    doc.set("service", "state_dir", quote((in.dir / "state").string()));
    doc.set("service", "status_interval_ms", "250");
    doc.set("service", "lock_memory", "false");
    doc.set("service", "run_duration_s", "1.0");
    doc.set("camera", "image_width", "320");
    doc.set("camera", "image_height", "240");
    doc.set("source", "kind", "\"replay\"");
    doc.set("source.replay", "path", quote(in.sequence.string()));
    doc.set("source.replay", "loop", "true");
    doc.set("source.replay", "pace", "\"fast\"");
    doc.set("dds", "domain_id", std::to_string(in.domainId));
    doc.set("threads.capture", "policy", "\"other\"");
    doc.set("threads.perception", "policy", "\"other\"");
    return doc;
}

}  // namespace

GeneratedCase CaseGenerator::generate(const CaseInputs& in, bool mutate) {
    GeneratedCase out;
    fs::create_directories(in.dir);
    TomlDoc doc = baseConfig(in);
    if (mutate) {
        if (chance(0.3)) {
            doc.set("source.replay", "path", quote(writeSequence(in, out).string()));
        }
        mutateConfig(doc, out, in);
        if (chance(0.1)) out.flags.push_back("--allow-test-keys");
        if (chance(0.05)) {
            fs::create_directories(in.dir / "flag-state");
            out.flags.insert(out.flags.end(), {"--state-dir", (in.dir / "flag-state").string()});
        }
    }
    // A camera source passing the check cannot be run here.
    for (const auto& t : doc.tables()) {
        for (const auto& l : t.lines) {
            if (t.name == "source" && l.key == "kind" && l.value == "\"dc1394\"") {
                out.needsCamera = true;
            }
        }
    }
    out.configText = finish(doc.text(), out);
    out.configPath = in.dir / "canopyd.toml";
    std::ofstream(out.configPath, std::ios::binary) << out.configText;
    return out;
}

void CaseGenerator::mutateConfig(TomlDoc& doc, GeneratedCase& out, const CaseInputs& in) {
    sequence_ = in.sequence;
    caseDir_ = in.dir;
    // Two in five cases change only keys, each to a valid value: accepted
    // configs with unusual combinations, which the daemon must then run.
    if (chance(0.4)) {
        const uint64_t keys = 2 + below(8);
        for (uint64_t i = 0; i < keys; ++i) mutateKey(doc, out, true);
        return;
    }
    const uint64_t count = 1 + below(2) + (chance(0.15) ? below(6) : 0);
    for (uint64_t i = 0; i < count; ++i) {
        const uint64_t what = below(10);
        if (what < 7) {
            mutateKey(doc, out, false);
        } else if (what < 9) {
            mutateStructure(doc, out);
        } else {
            invertRange(doc, out);
        }
    }
}

// A value inside the key's documented range (odd, multiple of 16 kept).
std::string CaseGenerator::validValue(const KeySpec& k) {
    const double u = static_cast<double>(below(1001)) / 1000.0;
    switch (k.kind) {
        case Kind::kInt: {
            double x =
                chance(0.2) ? (chance(0.5) ? k.lo : k.hi) : std::floor(k.lo + u * (k.hi - k.lo));
            if ((k.flags & kOdd) != 0 && std::fmod(x, 2.0) == 0) x = x + 1 > k.hi ? x - 1 : x + 1;
            if ((k.flags & kMult16) != 0) x = std::max(k.lo, std::floor(x / 16) * 16);
            return intText(x);
        }
        case Kind::kReal:
            return realText(chance(0.2) ? (chance(0.5) ? k.lo : k.hi) : k.lo + u * (k.hi - k.lo));
        case Kind::kBool:
            return chance(0.5) ? "true" : "false";
        case Kind::kChoice:
            return quote(k.choices[below(k.choices.size())]);
        default:
            return anyValue(k);
    }
}

// Any value class: edge, out of range, non-finite, huge, wrong type, odd or
// even broken, long or odd strings, odd paths.
std::string CaseGenerator::anyValue(const KeySpec& k) {
    if (chance(0.1)) return pick(wrongTypes());
    if (k.kind != Kind::kText && k.kind != Kind::kPath && k.kind != Kind::kStateDir &&
        chance(0.3)) {
        return validValue(k);
    }
    switch (k.kind) {
        case Kind::kInt:
            return pick(std::vector<std::string>{
                intText(k.lo - 1), intText(k.hi + 1), "9223372036854775807", "-9223372036854775808",
                "-1", "0", intText(k.lo + 1), intText(k.hi - 1), "0x7fffffffffffffff", "1_0",
                "99999999999999999999", "nan", "inf"});
        case Kind::kReal:
            return pick(std::vector<std::string>{
                realText(k.lo - 1e-9), realText(k.hi * 1.0001 + 1e-6), "nan", "inf", "-inf", "-nan",
                "1e308", "-1e308", "5e-324", "-0.0", "0", "1", "1e12", "1e-12"});
        case Kind::kBool:
            return pick(std::vector<std::string>{"\"true\"", "1"});
        case Kind::kChoice: {
            const std::string c = k.choices[below(k.choices.size())];
            std::string upper = c;
            for (char& ch : upper) ch = static_cast<char>(std::toupper(ch));
            return pick(std::vector<std::string>{quote(upper), quote(c + " "), "\"\"",
                                                 quote(longString(5000, 'x')), "3"});
        }
        case Kind::kText:
            return pick(std::vector<std::string>{"\"\"",
                                                 quote(longString(5000, 'a')),
                                                 quote(longString(300, 'b')),
                                                 "\"a/b\"",
                                                 "\"/lead\"",
                                                 "\"trail/\"",
                                                 "\"a//b\"",
                                                 "\"with space\"",
                                                 "\"t\\u00e9st\"",
                                                 "\"nul\\u0000x\"",
                                                 "\"tab\\tx\"",
                                                 "\"#\"",
                                                 "\"rt/x\"",
                                                 "\"*\"",
                                                 "\"a.b-c\"",
                                                 "\"canopy\"",
                                                 "\"0x00b09d0100000000\"",
                                                 "\"bus-reset@0.1,stall:3@0.2\"",
                                                 "\"unplug@-1\"",
                                                 "\"corrupt:99999999999@1\"",
                                                 "\"bogus@1\""});
        case Kind::kPath:
            return pick(std::vector<std::string>{
                "\"\"", "\"nonexistent\"", "\".\"", "\"canopyd.toml\"", "\"/dev/null\"",
                "\"/dev/zero\"", "\"/proc/self/status\"", quote(sequence_.string()),
                quote((sequence_ / "sequence.yaml").string()), quote(longString(5000, 'p')),
                quote(sequence_.string() + "/left")});
        case Kind::kStateDir:
            // Only inside the case folder: the fuzzer runs as root on CI.
            return pick(std::vector<std::string>{"\"\"", "\"rel-state\"", "\"deep/er/state\"",
                                                 "\"canopyd.toml\"", "\"/dev/null\"",
                                                 "\"/proc/self\"", quote(longString(300, 's')),
                                                 quote((caseDir_ / "state").string())});
    }
    return "0";
}

void CaseGenerator::mutateKey(TomlDoc& doc, GeneratedCase& out, bool validOnly) {
    const KeySpec& k = pick(keyTable());
    const std::string v = validOnly ? validValue(k) : anyValue(k);
    doc.set(k.table, k.key, v);
    out.mutations.push_back(
        std::string(k.table) + "." + k.key + " = " +
        (v.size() > 60 ? v.substr(0, 60) + "...(" + std::to_string(v.size()) + " chars)" : v));
}

void CaseGenerator::mutateStructure(TomlDoc& doc, GeneratedCase& out) {
    auto& tables = doc.tables();
    if (tables.empty()) return;
    switch (below(8)) {
        case 0: {
            const std::string name = tables[below(tables.size())].name;
            doc.eraseTable(name);
            out.mutations.push_back("removed table [" + name + "]");
            break;
        }
        case 1: {
            auto& t = tables[below(tables.size())];
            if (t.lines.empty()) break;
            const std::string key = t.lines[below(t.lines.size())].key;
            out.mutations.push_back("removed " + t.name + "." + key);
            doc.erase(t.name, key);
            break;
        }
        case 2: {
            const std::string name = tables[below(tables.size())].name;
            doc.set(name, "frobnicate", "1");
            out.mutations.push_back("unknown key " + name + ".frobnicate");
            break;
        }
        case 3:
            doc.set(pick(std::vector<std::string>{"perception.nonsense", "threads.gpu", "extra"}),
                    "x", "1");
            out.mutations.push_back("unknown table");
            break;
        case 4:
            doc.appendRaw("[service]\nsensor_id = 1\n");
            out.mutations.push_back("duplicate table [service]");
            break;
        case 5:
            doc.set("", "perception", "3");
            out.mutations.push_back("value where a table belongs");
            break;
        case 6:
            if (chance(0.3)) {
                doc.set("service", "frame_rate_hz", "15.0");  // replaced by deadline_ms
                out.mutations.push_back("obsolete key service.frame_rate_hz");
                break;
            }
            doc.set("test", pick(std::vector<std::string>{"stall_frame", "stall_ms"}), "2");
            out.mutations.push_back("[test] key");
            break;
        default:
            doc.set("camera", "image_width",
                    pick(std::vector<std::string>{"640", "319", "16", "4096"}));
            doc.set("camera", "image_height", pick(std::vector<std::string>{"480", "241", "16"}));
            out.mutations.push_back("camera size differs from the sequence");
            break;
    }
}

void CaseGenerator::invertRange(TomlDoc& doc, GeneratedCase& out) {
    struct Pair {
        const char* table;
        const char* lo;
        const char* hi;
    };
    static const std::vector<Pair> pairs = {
        {"perception.grid", "x_min_m", "x_max_m"},
        {"perception.grid", "y_min_m", "y_max_m"},
        {"perception.trunk", "min_diameter_m", "max_diameter_m"},
        {"source.camera", "ae_region_x0", "ae_region_x1"},
        {"source.camera", "ae_min_shutter_ms", "ae_max_shutter_ms"},
        {"source.camera", "backoff_initial_ms", "backoff_max_ms"},
    };
    const Pair& p = pick(pairs);
    const bool equal = chance(0.3);
    const bool isInt = std::string(p.lo).find("backoff") != std::string::npos;
    doc.set(p.table, p.lo, isInt ? "500" : "0.5");
    doc.set(p.table, p.hi, equal ? (isInt ? "500" : "0.5") : (isInt ? "100" : "0.2"));
    out.mutations.push_back(std::string(equal ? "empty" : "inverted") + " range " + p.table + "." +
                            p.lo + "/" + p.hi);
}

// Truncation or byte noise after everything else, sometimes.
std::string CaseGenerator::finish(std::string text, GeneratedCase& out) {
    if (out.mutations.empty() || !chance(0.05)) return text;
    if (chance(0.5)) {
        text.resize(below(text.size()));
        out.truncated = true;
        out.mutations.push_back("truncated at byte " + std::to_string(text.size()));
    } else {
        const size_t at = below(text.size());
        text[at] = static_cast<char>(below(256));
        out.mutations.push_back("byte " + std::to_string(at) + " replaced");
    }
    return text;
}

// ---------------------------------------------------------- the sequence

// The case's sequence: symlinks to the valid one's frames, its own
// sequence.yaml and timestamps.txt (mutated).
fs::path CaseGenerator::writeSequence(const CaseInputs& in, GeneratedCase& out) {
    const fs::path seq = in.dir / "seq";
    fs::create_directories(seq);
    for (const auto& e : fs::directory_iterator(in.sequence)) {
        const std::string name = e.path().filename().string();
        if (name == "sequence.yaml" || name == "timestamps.txt") continue;
        fs::create_symlink(e.path(), seq / name);
    }
    std::ifstream yamlIn(in.sequence / "sequence.yaml", std::ios::binary);
    std::string yaml((std::istreambuf_iterator<char>(yamlIn)), {});
    std::ifstream tsIn(in.sequence / "timestamps.txt", std::ios::binary);
    std::string ts((std::istreambuf_iterator<char>(tsIn)), {});
    const bool yamlToo = chance(0.75);
    if (yamlToo) yaml = mutateYaml(yaml, out);
    bool removeTs = false;
    if (!yamlToo || chance(0.3)) ts = mutateTimestamps(ts, out, removeTs);
    specialFile(seq / "sequence.yaml", yaml, out);
    if (!removeTs) specialFile(seq / "timestamps.txt", ts, out);
    out.mutatedSequence = true;
    return seq;
}

// Writes `text` to `file`, or rarely makes it a FIFO without a writer, a
// link to /dev/zero or a directory: readers must refuse, not block or grow.
void CaseGenerator::specialFile(const fs::path& file, const std::string& text, GeneratedCase& out) {
    const std::string name = file.filename().string();
    switch (chance(0.1) ? below(3) : 3) {
        case 0:
            ::mkfifo(file.c_str(), 0644);
            out.mutations.push_back(name + " is a FIFO");
            return;
        case 1:
            fs::create_symlink("/dev/zero", file);
            out.mutations.push_back(name + " -> /dev/zero");
            return;
        case 2:
            fs::create_directory(file);
            out.mutations.push_back(name + " is a directory");
            return;
        default:
            std::ofstream(file, std::ios::binary) << text;
    }
}

namespace {

// Replaces `key: ...` with `key: value`; an empty value removes the line.
std::string setYaml(std::string yaml, const std::string& key, const std::string& value) {
    const size_t at = yaml.find("\n" + key + ":");
    if (at == std::string::npos) return yaml + key + ": " + value + "\n";
    const size_t end = yaml.find('\n', at + 1);
    if (value.empty()) return yaml.erase(at + 1, end - at);
    return yaml.replace(at + 1, end - at - 1, key + ": " + value);
}

struct YamlKey {
    const char* key;
    std::vector<const char*> values;
};

const std::vector<YamlKey>& yamlKeys() {
    static const std::vector<YamlKey> keys = {
        {"fps", {"0", "1e12", "1e-12", ".nan", ".inf", "-15", "1", "240", "abc", "15"}},
        {"focal_px", {"0", "-250", "1e-12", "1e12", ".nan", "1", "250", "100000"}},
        {"cx", {"-1", "1e9", ".nan", "0", "320", "400"}},
        {"cy", {"-1", "1e9", ".inf", "0", "240"}},
        {"baseline_m", {"0", "-0.12", "1e-9", "1e6", ".nan", "0.5"}},
        {"mount_height_m", {"0", "-1", "100", "1e9", ".nan", "0.1", "10"}},
        {"mount_pitch_deg", {"-90", "90", "-91", "180", ".nan", "0", "45", "-89.9"}},
        {"image_width", {"0", "-1", "16", "640", "319", "100000", "3.5"}},
        {"image_height", {"0", "-1", "16", "480", "241", "100000"}},
        {"polarizer_left_deg", {"-1", "0", "90", "45", "360", "720", "-2", ".nan"}},
        {"polarizer_right_deg", {"-1", "0", "90", "45", "-1e300"}},
        {"frame_count", {"0", "1", "23", "25", "1000", "-1", "2147483648"}},
        {"rectified", {"0", "2", "-1", "1"}},
        {"format", {"terrain-sequence/2", "\"\"", "x"}},
    };
    return keys;
}

}  // namespace

std::string CaseGenerator::mutateYaml(std::string yaml, GeneratedCase& out) {
    const uint64_t count = 1 + below(3);
    for (uint64_t i = 0; i < count; ++i) {
        const uint64_t what = below(12);
        if (what < 8) {
            const YamlKey& k = pick(yamlKeys());
            const std::string v = k.values[below(k.values.size())];
            yaml = setYaml(yaml, k.key, v);
            out.mutations.push_back(std::string("sequence.yaml ") + k.key + ": " + v);
        } else if (what == 8) {
            const YamlKey& k = pick(yamlKeys());
            yaml = setYaml(yaml, k.key, "");
            out.mutations.push_back(std::string("sequence.yaml without ") + k.key);
        } else if (what == 9) {
            yaml = setYaml(setYaml(yaml, "polarizer_left_deg", "-1"), "polarizer_right_deg", "-1");
            out.mutations.push_back("sequence.yaml polarizers -1/-1");
        } else if (what == 10) {
            yaml += "unknown_key: 3\n";
            out.mutations.push_back("sequence.yaml unknown key");
        } else {
            yaml.resize(below(yaml.size()));
            out.mutations.push_back("sequence.yaml truncated at " + std::to_string(yaml.size()));
        }
    }
    return yaml;
}

std::string CaseGenerator::mutateTimestamps(const std::string& text, GeneratedCase& out,
                                            bool& remove) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    std::string result;
    switch (below(9)) {
        case 0:
            remove = true;
            out.mutations.push_back("timestamps.txt removed");
            return "";
        case 1:
            out.mutations.push_back("timestamps.txt empty");
            return "";
        case 2:
            for (auto it = lines.rbegin(); it != lines.rend(); ++it) result += *it + "\n";
            out.mutations.push_back("timestamps.txt reversed");
            return result;
        case 3:
            for (size_t i = 0; i < lines.size(); ++i) result += std::to_string(i) + " 0\n";
            out.mutations.push_back("timestamps.txt all 0 us");
            return result;
        case 4:
            for (size_t i = 0; i < 5 && i < lines.size(); ++i) result += lines[i] + "\n";
            out.mutations.push_back("timestamps.txt first 5 lines");
            return result;
        case 5:
            result = text + "24 99999999999999999999\n25 -5\n";
            out.mutations.push_back("timestamps.txt extra huge/negative lines");
            return result;
        case 6:
            for (size_t i = 0; i < lines.size(); ++i) {
                result += std::to_string(i * 2) + " " + std::to_string(i * 66667) + "\n";
            }
            out.mutations.push_back("timestamps.txt non-contiguous indices");
            return result;
        case 7:
            result = text + "garbage line\n";
            out.mutations.push_back("timestamps.txt garbage line");
            return result;
        default:
            for (size_t i = 0; i < lines.size(); ++i) {
                result += std::to_string(i) + " " + std::to_string(i * 1'000'000'000'000ULL) + "\n";
            }
            out.mutations.push_back("timestamps.txt 11-day frame intervals");
            return result;
    }
}

}  // namespace canopy::fuzz

// canopy-config-fuzz: generates one test case, a canopyd config (a valid
// base config with mutations drawn from a table of keys and value classes)
// and optionally a mutated copy of the replay sequence's sequence.yaml and
// timestamps.txt. Everything is drawn from a per-case random stream, so a
// (seed, case) pair always gives the same files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace canopy::fuzz {

struct KeySpec;  // a config key, its type and range (case_generator.cpp)

// A TOML document kept as ordered tables of `key = value text` lines, so a
// mutation can replace, add or drop a line, a table or the whole syntax.
struct TomlLine {
    std::string key;
    std::string value;  // TOML text, already quoted for strings
};
struct TomlTable {
    std::string name;
    std::vector<TomlLine> lines;
};
class TomlDoc {
  public:
    void set(const std::string& table, const std::string& key, const std::string& value);
    void erase(const std::string& table, const std::string& key);
    void eraseTable(const std::string& table);
    void appendRaw(const std::string& text) { raw_ += text; }
    std::string text() const;
    std::vector<TomlTable>& tables() { return tables_; }

  private:
    TomlTable& table(const std::string& name);
    std::vector<TomlTable> tables_;
    std::string raw_;  // appended after the tables (duplicates, garbage)
};

struct CaseInputs {
    std::filesystem::path dir;       // the case's folder (config, state, seq copy)
    std::filesystem::path sequence;  // the valid replay sequence
    uint32_t domainId = 0;           // set by the runner, one domain per case
};

struct GeneratedCase {
    std::string configText;
    std::filesystem::path configPath;
    std::vector<std::string> flags;      // extra canopyd flags (both runs)
    std::vector<std::string> mutations;  // what was done, for the report
    bool mutatedSequence = false;
    bool needsCamera = false;  // kind = "dc1394": the daemon is not run
    bool truncated = false;    // the text was cut (syntax error expected)
};

class CaseGenerator {
  public:
    CaseGenerator(uint64_t seed, uint64_t caseIndex);
    // Writes the case's files below `in.dir`; `mutate` false gives the base.
    GeneratedCase generate(const CaseInputs& in, bool mutate);

  private:
    using Rng = std::mt19937_64;
    void mutateConfig(TomlDoc& doc, GeneratedCase& out, const CaseInputs& in);
    void mutateKey(TomlDoc& doc, GeneratedCase& out, bool validOnly);
    std::string validValue(const KeySpec& k);
    std::string anyValue(const KeySpec& k);
    void mutateStructure(TomlDoc& doc, GeneratedCase& out);
    void invertRange(TomlDoc& doc, GeneratedCase& out);
    std::filesystem::path writeSequence(const CaseInputs& in, GeneratedCase& out);
    std::string mutateYaml(std::string yaml, GeneratedCase& out);
    std::string mutateTimestamps(const std::string& text, GeneratedCase& out, bool& remove);
    void specialFile(const std::filesystem::path& file, const std::string& text,
                     GeneratedCase& out);
    std::string finish(std::string text, GeneratedCase& out);

    uint64_t below(uint64_t n) { return n == 0 ? 0 : rng_() % n; }
    bool chance(double p) { return static_cast<double>(rng_() >> 11) * 0x1.0p-53 < p; }
    template <typename T>
    const T& pick(const std::vector<T>& v) {
        return v[below(v.size())];
    }
    Rng rng_;
    std::filesystem::path sequence_;  // the valid sequence (path values)
    std::filesystem::path caseDir_;   // state_dir values stay inside it
};

}  // namespace canopy::fuzz

// The building blocks of canopyd's config tables (config.cpp). A key is one
// entry of data: its name, the member it fills, what its value must be, its
// unit and whether a reload may change it. The reader, the range check, the
// restart diff and the docs check (configKeys()) are all driven from these
// entries, so a new key is one entry plus its line in docs/config.md.
// Start-up / reload code only (allocates, not real-time).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <span>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <toml++/toml.h>

#include "canopy/service/config.h"

namespace canopy::service::schema {

// One value of a string-enum key and the member value it stands for.
struct Choice {
    template <typename E>
    constexpr Choice(const char* n, E v) : name(n), value(static_cast<int64_t>(v)) {}
    const char* name;
    int64_t value;
};

// What a key's value must be, beyond the type of its member.
enum class Rule : uint8_t {
    kAny,                  // any value of the member's type
    kRange,                // min <= value <= max
    kOddInRange,           // and odd
    kMultipleOf16InRange,  // and a multiple of 16
    kNonEmpty,             // a string other than ""
    kOneOf,                // a string out of `choices`
    kHexGuid,              // a string holding a 64-bit GUID; "" keeps the default
    kRetired,              // the key is gone; `message` says what replaced it
};

struct Check {
    Rule rule = Rule::kAny;
    // long double holds every int64 and every double bound exactly; a bound
    // is converted to the member's type before it is compared or printed.
    long double min = 0;
    long double max = 0;
    std::span<const Choice> choices = {};
    const char* message = nullptr;  // kRetired
    // A string's own syntax: "" when fine, else what is wrong (sim faults).
    std::string (*validate)(const std::string&) = nullptr;
};

// An enum (or bool, or code) member read through its choices.
template <typename S>
struct EnumMember {
    int64_t (*get)(const S&);
    void (*set)(S&, int64_t);
};

// The member of struct S a key fills; monostate for a retired key.
template <typename S>
using Member = std::variant<double S::*, float S::*, int S::*, int64_t S::*, uint32_t S::*,
                            uint64_t S::*, bool S::*, std::string S::*, std::filesystem::path S::*,
                            EnumMember<S>, std::monostate>;

enum class Reload : uint8_t { kLive, kRestart };
inline constexpr Reload kLive = Reload::kLive;        // applied by a SIGHUP reload
inline constexpr Reload kRestart = Reload::kRestart;  // a reload changing it is refused

// One key of a TOML table whose value lives in struct S.
template <typename S>
struct Key {
    const char* name = nullptr;
    Member<S> member;
    Check check;
    const char* unit = "-";  // as docs/config.md's unit column says it
    Reload reload = kRestart;
};

// --- The entry kinds -------------------------------------------------------

// Bounds are written in the member's kind (integer or real) and kept exactly.
template <typename S, typename T>
constexpr Key<S> bounded(Rule rule, const char* name, T S::*m, auto min, auto max, const char* unit,
                         Reload reload) {
    const Check check{rule, static_cast<long double>(min), static_cast<long double>(max)};
    return {name, m, check, unit, reload};
}
template <typename S, typename T>
constexpr Key<S> inRange(const char* name, T S::*m, auto min, auto max, const char* unit,
                         Reload reload) {
    return bounded(Rule::kRange, name, m, min, max, unit, reload);
}
template <typename S>
constexpr Key<S> oddInRange(const char* name, int S::*m, int min, int max, const char* unit,
                            Reload reload) {
    return bounded(Rule::kOddInRange, name, m, min, max, unit, reload);
}
template <typename S>
constexpr Key<S> multipleOf16InRange(const char* name, int S::*m, int min, int max,
                                     const char* unit, Reload reload) {
    return bounded(Rule::kMultipleOf16InRange, name, m, min, max, unit, reload);
}
template <typename S>
constexpr Key<S> flag(const char* name, bool S::*m, Reload reload) {
    return {name, m, {}, "-", reload};
}
// A string or path member; `unit` is "path" for paths.
template <typename S, typename T>
constexpr Key<S> text(const char* name, T S::*m, const char* unit, Reload reload) {
    return {name, m, {}, unit, reload};
}
template <typename S>
constexpr Key<S> nonEmptyText(const char* name, std::string S::*m, Reload reload) {
    return {name, m, {Rule::kNonEmpty}, "-", reload};
}
template <typename S>
constexpr Key<S> checkedText(const char* name, std::string S::*m,
                             std::string (*validate)(const std::string&), Reload reload) {
    Check check;
    check.validate = validate;
    return {name, m, check, "-", reload};
}
template <typename S>
constexpr Key<S> hexGuid(const char* name, uint64_t S::*m, Reload reload) {
    return {name, m, {Rule::kHexGuid}, "-", reload};
}
template <typename S>
constexpr Key<S> retired(const char* name, const char* replacedBy) {
    Check check;
    check.rule = Rule::kRetired;
    check.message = replacedBy;
    return {name, std::monostate{}, check, "-", kLive};
}

template <typename>
struct MemberTraits;
template <typename S, typename T>
struct MemberTraits<T S::*> {
    using Struct = S;
    using Type = T;
};

// A string naming one of `choices`, stored in the enum (or bool) member M.
template <auto M>
constexpr auto oneOf(const char* name, std::span<const Choice> choices, Reload reload) {
    using S = typename MemberTraits<decltype(M)>::Struct;
    using T = typename MemberTraits<decltype(M)>::Type;
    const EnumMember<S> member{[](const S& s) { return static_cast<int64_t>(s.*M); },
                               [](S& s, int64_t v) { s.*M = static_cast<T>(v); }};
    return Key<S>{name, member, {Rule::kOneOf, 0, 0, choices}, "-", reload};
}

// --- Reading ---------------------------------------------------------------

// All errors of one file, each naming file, line, column and key.
class ErrorList {
  public:
    explicit ErrorList(std::string file) : file_(std::move(file)) {}
    void add(const toml::source_region& where, const std::string& key, const std::string& what);
    void addPlain(const std::string& what) { lines_.push_back(file_ + ": " + what); }
    bool empty() const { return lines_.empty(); }
    std::string joined() const;

  private:
    std::string file_;
    std::vector<std::string> lines_;
};

// One TOML table: hands out its keys' nodes and reports, at finish(), the
// keys nobody asked for as unknown.
class TableReader {
  public:
    TableReader(const toml::table* table, std::string path, ErrorList& errors)
        : table_(table), path_(std::move(path)), errors_(errors) {}

    // The sub-table `key` (an error if `key` holds a value instead).
    const toml::table* subTable(const char* key);
    // The key's node, or null when absent; the key counts as known.
    const toml::node* take(const char* key);
    const toml::node* node(const char* key) const { return table_ ? table_->get(key) : nullptr; }
    void skip(const char* key) { used_.insert(key); }
    std::string qualified(const std::string& key) const {
        return path_.empty() ? key : path_ + "." + key;
    }
    void error(const toml::node& n, const std::string& key, const std::string& what) {
        errors_.add(n.source(), qualified(key), what);
    }
    ErrorList& errors() { return errors_; }
    void reportUnknown();

  private:
    const toml::table* table_;
    std::string path_;
    ErrorList& errors_;
    std::set<std::string> used_;
};

// The readers of a document's tables by dotted path, made on first use
// (parents first); finish() reports unknown keys, inner tables first.
class Document {
  public:
    Document(const toml::table& root, ErrorList& errors);
    TableReader& table(const std::string& path);
    void finish();

  private:
    ErrorList& errors_;
    std::map<std::string, TableReader> readers_;
    std::vector<TableReader*> order_;
};

// Reads one value of the member type T into `out` (false: error reported).
template <typename T>
bool readValue(const toml::node& n, const Check& check, TableReader& t, const char* key, T& out);

template <typename S>
void readKey(const Key<S>& k, TableReader& t, S& s) {
    const toml::node* n = t.take(k.name);
    if (!n) return;
    std::visit(
        [&](auto m) {
            using M = decltype(m);
            if constexpr (std::is_same_v<M, std::monostate>) {
                t.error(*n, k.name, k.check.message);
            } else if constexpr (std::is_same_v<M, EnumMember<S>>) {
                int64_t v = 0;
                if (readValue(*n, k.check, t, k.name, v)) m.set(s, v);
            } else {
                readValue(*n, k.check, t, k.name, s.*m);
            }
        },
        k.member);
}

template <typename S>
bool sameValue(const Key<S>& k, const S& a, const S& b) {
    return std::visit(
        [&](auto m) {
            using M = decltype(m);
            if constexpr (std::is_same_v<M, std::monostate>) {
                return true;
            } else if constexpr (std::is_same_v<M, EnumMember<S>>) {
                return m.get(a) == m.get(b);
            } else {
                return a.*m == b.*m;
            }
        },
        k.member);
}

// --- Sections: the keys of one struct inside one TOML table -----------------

// A TOML table may fill several structs ([source.camera]); each is a section.
struct Section {
    std::string table;  // dotted path: "perception.water"
    void (*read)(TableReader& t, ServiceConfig& c);
    // Appends the qualified names of the restart keys that differ.
    void (*diff)(const ServiceConfig& a, const ServiceConfig& b, const std::string& table,
                 std::vector<std::string>& changed);
    void (*list)(const std::string& table, std::vector<ConfigKeyInfo>& out);
};

template <auto& Keys, typename In>
void readSection(TableReader& t, ServiceConfig& c) {
    auto& s = In{}(c);
    for (const auto& k : Keys) readKey(k, t, s);
}

template <auto& Keys, typename In>
void diffSection(const ServiceConfig& a, const ServiceConfig& b, const std::string& table,
                 std::vector<std::string>& changed) {
    for (const auto& k : Keys) {
        if (k.reload == kRestart && !sameValue(k, In{}(a), In{}(b))) {
            changed.push_back(table + "." + k.name);
        }
    }
}

template <auto& Keys>
void listSection(const std::string& table, std::vector<ConfigKeyInfo>& out) {
    for (const auto& k : Keys) {
        out.push_back(
            {table + "." + k.name, k.unit, k.reload == kRestart, k.check.rule == Rule::kRetired});
    }
}

// `in` picks the struct out of a config: [](auto& c) -> auto& { return c.dds; }
// (a captureless generic lambda, so it serves const and non-const configs).
template <auto& Keys, typename In>
Section section(std::string table, In /*in*/) {
    return {std::move(table), &readSection<Keys, In>, &diffSection<Keys, In>, &listSection<Keys>};
}

}  // namespace canopy::service::schema

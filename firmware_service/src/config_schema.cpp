// Reading one TOML value for a config key: its type, its rule and the
// error messages naming file, line, column and key (config_schema.h).
#include "config_schema.h"

#include <sstream>

namespace canopy::service::schema {

void ErrorList::add(const toml::source_region& where, const std::string& key,
                    const std::string& what) {
    std::ostringstream os;
    os << file_ << ':' << where.begin.line << ':' << where.begin.column << ": key '" << key
       << "': " << what;
    lines_.push_back(os.str());
}

std::string ErrorList::joined() const {
    std::string out;
    for (const auto& l : lines_) out += (out.empty() ? "" : "\n") + l;
    return out;
}

const toml::table* TableReader::subTable(const char* key) {
    const toml::node* n = take(key);
    if (n && !n->is_table()) {
        error(*n, key, "must be a table");
        return nullptr;
    }
    return n ? n->as_table() : nullptr;
}

const toml::node* TableReader::take(const char* key) {
    used_.insert(key);
    return node(key);
}

void TableReader::reportUnknown() {
    if (!table_) return;
    for (auto&& [k, v] : *table_) {
        if (!used_.count(std::string(k.str()))) {
            errors_.add(k.source(), qualified(std::string(k.str())), "unknown key");
        }
    }
}

Document::Document(const toml::table& root, ErrorList& errors) : errors_(errors) {
    auto [it, added] = readers_.try_emplace("", &root, "", errors_);
    order_.push_back(&it->second);
}

TableReader& Document::table(const std::string& path) {
    if (auto it = readers_.find(path); it != readers_.end()) return it->second;
    const size_t dot = path.rfind('.');
    TableReader& parent = table(dot == std::string::npos ? "" : path.substr(0, dot));
    const std::string leaf = dot == std::string::npos ? path : path.substr(dot + 1);
    const toml::table* sub = parent.subTable(leaf.c_str());
    auto [it, added] = readers_.try_emplace(path, sub, path, errors_);
    order_.push_back(&it->second);
    return it->second;
}

void Document::finish() {
    for (auto it = order_.rbegin(); it != order_.rend(); ++it) (*it)->reportUnknown();
}

namespace {

bool hasRange(Rule rule) {
    return rule == Rule::kRange || rule == Rule::kOddInRange || rule == Rule::kMultipleOf16InRange;
}

template <typename T>
bool readNumber(const toml::node& n, const Check& check, TableReader& t, const char* key, T& out) {
    constexpr bool kIntegral = std::is_integral_v<T>;
    double v = 0.0;
    if (n.is_integer()) {
        v = static_cast<double>(n.as_integer()->get());
    } else if (n.is_floating_point() && !kIntegral) {
        v = n.as_floating_point()->get();
    } else {
        t.error(n, key, kIntegral ? "must be an integer" : "must be a number");
        return false;
    }
    if (hasRange(check.rule)) {
        const auto min = static_cast<T>(check.min);
        const auto max = static_cast<T>(check.max);
        if (!(v >= static_cast<double>(min) && v <= static_cast<double>(max))) {
            std::ostringstream os;
            os << "value " << v << " out of range [" << min << ", " << max << "]";
            t.error(n, key, os.str());
            return false;
        }
    }
    out = static_cast<T>(v);
    if constexpr (kIntegral) {
        if (check.rule == Rule::kOddInRange && out % 2 == 0) {
            t.error(n, key, "must be odd");
            return false;
        }
        if (check.rule == Rule::kMultipleOf16InRange && out % 16 != 0) {
            t.error(n, key, "must be a multiple of 16");
            return false;
        }
    }
    return true;
}

bool readChoice(const toml::node& n, const Check& check, TableReader& t, const char* key,
                int64_t& out) {
    std::string names;
    for (const Choice& c : check.choices) {
        names += (names.empty() ? "" : ", ") + std::string("\"") + c.name + "\"";
        if (n.is_string() && n.as_string()->get() == c.name) {
            out = c.value;
            return true;
        }
    }
    t.error(n, key, "must be one of " + names);
    return false;
}

bool readString(const toml::node& n, TableReader& t, const char* key, std::string& out) {
    if (!n.is_string()) {
        t.error(n, key, "must be a string");
        return false;
    }
    out = n.as_string()->get();
    return true;
}

// "0x00b09d0100a1b2c3" (or any base strtoull takes); "" keeps the default.
bool readGuid(const toml::node& n, TableReader& t, const char* key, uint64_t& out) {
    std::string text;
    if (!readString(n, t, key, text)) return false;
    if (text.empty()) return true;
    try {
        size_t used = 0;
        const uint64_t guid = std::stoull(text, &used, 0);
        if (used != text.size()) throw std::invalid_argument(text);
        out = guid;
        return true;
    } catch (const std::exception&) {
        t.error(n, key,
                "must be a hex GUID like \"0x00b09d0100a1b2c3\" (or \"\" for the first "
                "Bumblebee2)");
        return false;
    }
}

}  // namespace

template <typename T>
bool readValue(const toml::node& n, const Check& check, TableReader& t, const char* key, T& out) {
    if constexpr (std::is_same_v<T, bool>) {
        if (!n.is_boolean()) {
            t.error(n, key, "must be true or false");
            return false;
        }
        out = n.as_boolean()->get();
        return true;
    } else if constexpr (std::is_same_v<T, std::string>) {
        if (!readString(n, t, key, out)) return false;
        if (check.rule == Rule::kNonEmpty && out.empty()) {
            t.error(n, key, "must not be empty");
            return false;
        }
        if (check.validate) {
            if (std::string why = check.validate(out); !why.empty()) {
                t.error(n, key, why);
                return false;
            }
        }
        return true;
    } else if constexpr (std::is_same_v<T, std::filesystem::path>) {
        std::string text;
        if (!readString(n, t, key, text)) return false;
        out = text;
        return true;
    } else if constexpr (std::is_same_v<T, uint64_t>) {
        return readGuid(n, t, key, out);
    } else {
        if constexpr (std::is_same_v<T, int64_t>) {
            if (check.rule == Rule::kOneOf) return readChoice(n, check, t, key, out);
        }
        return readNumber(n, check, t, key, out);
    }
}

template bool readValue(const toml::node&, const Check&, TableReader&, const char*, double&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, float&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, int&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, int64_t&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, uint32_t&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, uint64_t&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, bool&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*, std::string&);
template bool readValue(const toml::node&, const Check&, TableReader&, const char*,
                        std::filesystem::path&);

}  // namespace canopy::service::schema

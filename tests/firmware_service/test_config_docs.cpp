// docs/config.md against the config's descriptor tables (configKeys()):
// every key of every table has its line in the reference, every documented
// key exists, and each line's unit and *restart* mark say what the table
// says. A new key is one table entry plus its doc line; this test fails
// until both are there.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "canopy/service/config.h"

namespace canopy::service {
namespace {

// What one key line of the reference says.
struct DocKey {
    std::string unit;  // "" when its table has no unit column
    bool restart = false;
    int line = 0;
};

std::string trimmed(const std::string& cell) {
    const size_t b = cell.find_first_not_of(" \t");
    const size_t e = cell.find_last_not_of(" \t");
    return b == std::string::npos ? "" : cell.substr(b, e - b + 1);
}

// The cells of a table row; "\|" is a '|' inside a cell.
std::vector<std::string> cells(const std::string& row) {
    std::vector<std::string> out;
    std::string cell;
    for (size_t i = 1; i < row.size(); ++i) {  // past the leading '|'
        if (row[i] == '\\' && i + 1 < row.size() && row[i + 1] == '|') {
            cell += row[++i];
        } else if (row[i] == '|') {
            out.push_back(trimmed(cell));
            cell.clear();
        } else {
            cell += row[i];
        }
    }
    return out;
}

// The key names of a row's first cell: "`x_min_m`, `x_max_m`".
std::vector<std::string> keyNames(const std::string& cell) {
    std::vector<std::string> out;
    static const std::regex kName("`([a-z0-9_]+)`");
    for (std::sregex_iterator it(cell.begin(), cell.end(), kName), end; it != end; ++it) {
        out.push_back((*it)[1]);
    }
    return out;
}

// Key lines are table rows whose first cell names keys in backticks, under a
// heading that names TOML tables ("## [service]", "## [threads.a], [threads.b]").
// A heading that does not start with '[' ends the reference part.
std::map<std::string, DocKey> documentedKeys(std::istream& doc) {
    static const std::regex kHeading("^#{1,4} (.*)$");
    static const std::regex kTable("\\[([a-z0-9_.]+)\\]");
    std::map<std::string, DocKey> keys;
    std::vector<std::string> tables;
    int unitColumn = -1;
    std::string line;
    for (int n = 1; std::getline(doc, line); ++n) {
        std::smatch m;
        if (std::regex_match(line, m, kHeading)) {
            tables.clear();
            const std::string title = m[1];
            if (title.empty() || title[0] != '[') continue;
            for (std::sregex_iterator it(title.begin(), title.end(), kTable), end; it != end;
                 ++it) {
                tables.push_back((*it)[1]);
            }
        } else if (line.rfind("| key |", 0) == 0) {
            const auto header = cells(line);
            unitColumn = -1;
            for (size_t i = 0; i < header.size(); ++i) {
                if (header[i] == "unit") unitColumn = static_cast<int>(i);
            }
        } else if (line.rfind("| `", 0) == 0 && !tables.empty()) {
            const auto row = cells(line);
            DocKey key;
            key.unit = unitColumn >= 0 && static_cast<size_t>(unitColumn) < row.size()
                           ? row[static_cast<size_t>(unitColumn)]
                           : "";
            key.restart = line.find("*restart*") != std::string::npos;
            key.line = n;
            for (const auto& table : tables) {
                for (const auto& name : keyNames(row[0])) keys[table + "." + name] = key;
            }
        }
    }
    return keys;
}

std::map<std::string, DocKey> referenceKeys() {
    std::ifstream doc(CANOPY_CONFIG_DOC);
    EXPECT_TRUE(doc.good()) << CANOPY_CONFIG_DOC;
    return documentedKeys(doc);
}

std::map<std::string, ConfigKeyInfo> tableKeys() {
    std::map<std::string, ConfigKeyInfo> keys;
    for (auto& k : configKeys()) {
        if (!k.retired) keys[k.name] = k;
    }
    return keys;
}

TEST(ConfigDocsParser, ReadsMultiKeyCellsMultiTableHeadingsUnitsAndMarks) {
    std::istringstream doc(R"(# title
## [a]
| key | type | unit | meaning |
|---|---|---|---|
| `x`, `y` | real \| int | m | both *restart* |
## [t.p], [t.q]
| key | type | meaning |
| `z` | int | live |
## `[a]` and friends
| `w` | - | not a key line |
)");

    const auto sut = documentedKeys(doc);

    ASSERT_EQ(sut.size(), 4u);
    EXPECT_EQ(sut.at("a.x").unit, "m");
    EXPECT_TRUE(sut.at("a.y").restart);
    EXPECT_EQ(sut.at("a.y").line, 5);
    EXPECT_EQ(sut.at("t.p.z").unit, "");
    EXPECT_FALSE(sut.at("t.q.z").restart);
    EXPECT_EQ(sut.count("a.w"), 0u);
}

TEST(ConfigDocs, EveryTableKeyIsDocumented) {
    const auto documented = referenceKeys();
    for (const auto& [name, key] : tableKeys()) {
        EXPECT_EQ(documented.count(name), 1u) << name << " has no line in docs/config.md";
    }
}

TEST(ConfigDocs, EveryDocumentedKeyIsInATable) {
    const auto tables = tableKeys();
    for (const auto& [name, doc] : referenceKeys()) {
        EXPECT_EQ(tables.count(name), 1u)
            << "docs/config.md:" << doc.line << " documents " << name << ", no table has it";
    }
}

TEST(ConfigDocs, UnitsAndRestartMarksMatchTheTables) {
    const auto tables = tableKeys();
    for (const auto& [name, doc] : referenceKeys()) {
        const auto it = tables.find(name);
        if (it == tables.end()) continue;  // EveryDocumentedKeyIsInATable says so
        if (!doc.unit.empty()) {
            EXPECT_EQ(doc.unit, it->second.unit) << "docs/config.md:" << doc.line << " " << name;
        }
        EXPECT_EQ(doc.restart, it->second.restart)
            << "docs/config.md:" << doc.line << " " << name
            << (it->second.restart ? " needs a restart: mark it *restart*"
                                   : " reloads live: no *restart* mark");
    }
}

}  // namespace
}  // namespace canopy::service

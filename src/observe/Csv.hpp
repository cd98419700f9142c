#pragma once
/// CSV, the one way grainreel reads and writes it: numbers in the shortest text that reads back
/// as the same double (std::to_chars guarantees the round trip, so a time k x 0.001 is written
/// 0.06, not 0.060000000000000005); rows split at commas, each cell trimmed of blanks, a
/// trailing comma an empty last cell (RFC 4180, without quoting: no grainreel file needs it).

#include <charconv>
#include <filesystem>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace grainreel::observe {

inline void writeNumber(std::ostream& out, double x) {
    char buf[32];  // the shortest form of any double takes at most 24 characters
    const auto result = std::to_chars(buf, buf + sizeof buf, x);
    out.write(buf, result.ptr - buf);
}

/// The cells of one row, each without leading or trailing spaces, tabs and '\r'.
std::vector<std::string> splitCsvRow(std::string_view line);

/// splitCsvRow(line).size() without making the cells (an empty line has none).
std::size_t countCsvCells(std::string_view line);

/// A file with a header line: each row as column name -> cell text (cells past the header's
/// width are dropped, missing ones absent). An unreadable or empty file gives no rows.
std::vector<std::map<std::string, std::string>> readCsvRows(const std::filesystem::path& path);

}  // namespace grainreel::observe

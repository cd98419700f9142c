#include "observe/Csv.hpp"

#include <algorithm>
#include <fstream>

namespace grainreel::observe {

std::vector<std::string> splitCsvRow(std::string_view line) {
    std::vector<std::string> cells;
    if (line.empty()) return cells;
    std::size_t begin = 0;
    while (true) {
        std::size_t end = line.find(',', begin);
        const bool last = end == std::string_view::npos;
        if (last) end = line.size();
        const std::string_view cell = line.substr(begin, end - begin);
        const auto b = cell.find_first_not_of(" \t\r"), e = cell.find_last_not_of(" \t\r");
        cells.emplace_back(b == std::string_view::npos ? std::string_view() : cell.substr(b, e - b + 1));
        if (last) return cells;
        begin = end + 1;
    }
}

std::size_t countCsvCells(std::string_view line) {
    return line.empty() ? 0 : static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

std::vector<std::map<std::string, std::string>> readCsvRows(const std::filesystem::path& path) {
    std::vector<std::map<std::string, std::string>> rows;
    std::ifstream in(path);
    std::string line;
    if (!std::getline(in, line)) return rows;
    const std::vector<std::string> header = splitCsvRow(line);
    while (std::getline(in, line)) {
        const std::vector<std::string> cells = splitCsvRow(line);
        std::map<std::string, std::string>& row = rows.emplace_back();
        for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) row[header[k]] = cells[k];
    }
    return rows;
}

}  // namespace grainreel::observe

// observe/Csv: the one CSV reader and number writer of the outputs and the start files.
#include "observe/Csv.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace grainreel::observe;
using Cells = std::vector<std::string>;

TEST(Csv, CellsAreTrimmedAndATrailingCommaIsAnEmptyLastCell) {
    EXPECT_EQ(splitCsvRow(" x ,\tz\r"), (Cells{"x", "z"}));
    EXPECT_EQ(splitCsvRow("1,2,"), (Cells{"1", "2", ""}));
    EXPECT_EQ(splitCsvRow(",,"), (Cells{"", "", ""}));
    EXPECT_EQ(splitCsvRow(""), Cells{});
    for (const char* line : {"1,2,", ",,", "", "a", " a , b "})
        EXPECT_EQ(countCsvCells(line), splitCsvRow(line).size()) << line;
}

TEST(Csv, NumbersAreWrittenInTheirShortestRoundTripForm) {
    std::ostringstream out;
    writeNumber(out, 60 * 0.001);
    out << ' ';
    writeNumber(out, 0.1 + 0.2);
    EXPECT_EQ(out.str(), "0.06 0.30000000000000004");
}

TEST(Csv, RowsAreReadByColumnName) {
    const auto path = std::filesystem::temp_directory_path() / "grainreel_csv_test.csv";
    std::ofstream(path) << "t,first_crack_t\n0.1,\n0.2,0.05\n";
    const auto rows = readCsvRows(path);
    std::filesystem::remove(path);
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0].at("t"), "0.1");
    EXPECT_EQ(rows[0].at("first_crack_t"), "");
    EXPECT_EQ(rows[1].at("first_crack_t"), "0.05");
    EXPECT_TRUE(readCsvRows("/nonexistent/grainreel.csv").empty());
}

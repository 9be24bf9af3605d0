#pragma once
// Time series as CSV: a header line of "name [unit]" columns, one row per output time.
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace fb {

class CsvSeries {
public:
    // append = true continues an existing file (restart into the same run directory). Its rows
    // whose first column (the step) lies past keep_through are dropped first: a restart from an
    // earlier checkpoint writes them again, and a series holds each step once.
    CsvSeries(const std::string& path, std::vector<std::string> columns, bool append,
              double keep_through = std::numeric_limits<double>::infinity());
    void row(const std::vector<double>& values);
    void flush() { out_.flush(); }

private:
    std::ofstream out_;
    std::size_t ncol_;
};

} // namespace fb

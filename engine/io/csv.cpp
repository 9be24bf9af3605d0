#include "engine/io/csv.hpp"

#include "engine/errors.hpp"

#include <charconv>
#include <filesystem>
#include <string>
#include <vector>

namespace fb {

namespace {
// Rewrites the series at path without the rows whose first field is above keep_through (the
// header and any row whose first field does not parse are kept). Through a temporary file and
// a rename, so an interruption leaves the old file or the new one, never half of one.
void drop_rows_after(const std::string& path, double keep_through) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    bool dropped = false;
    for (std::string line; std::getline(in, line);) {
        double step = 0;
        const auto r = std::from_chars(line.data(), line.data() + line.size(), step);
        if (r.ec == std::errc() && step > keep_through) {
            dropped = true;
            continue;
        }
        lines.push_back(std::move(line));
    }
    in.close();
    if (!dropped)
        return;
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        for (const auto& l : lines)
            out << l << '\n';
        if (!out)
            throw ConfigError("--out", tmp, "a writable directory");
    }
    std::filesystem::rename(tmp, path);
}
} // namespace

CsvSeries::CsvSeries(const std::string& path, std::vector<std::string> columns, bool append,
                     double keep_through)
    : ncol_(columns.size()) {
    const bool existed = std::filesystem::exists(path) && std::filesystem::file_size(path) > 0;
    if (append && existed)
        drop_rows_after(path, keep_through);
    out_.open(path, append ? std::ios::app : std::ios::trunc);
    if (!out_)
        throw ConfigError("--out", path, "a writable directory");
    if (!(append && existed)) {
        for (std::size_t i = 0; i < columns.size(); ++i)
            out_ << (i ? "," : "") << columns[i];
        out_ << '\n';
    }
}

void CsvSeries::row(const std::vector<double>& values) {
    char buf[32];
    for (std::size_t i = 0; i < values.size() && i < ncol_; ++i) {
        auto r = std::to_chars(buf, buf + sizeof buf, values[i]);
        if (i)
            out_ << ',';
        out_.write(buf, r.ptr - buf);
    }
    out_ << '\n';
}

} // namespace fb

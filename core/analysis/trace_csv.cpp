// The trace file's rows written and read (trace_csv.h).
#include "core/analysis/trace_csv.h"

#include "core/base/number_format.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

namespace delta {

namespace {

constexpr int kFields = 10;
const char* const kFieldNames[kFields] = {"t_s",     "x_mm",    "y_mm",  "z_mm",  "count_a",
                                          "count_b", "count_c", "set_a", "set_b", "set_c"};

void appendInt(std::string& out, std::int32_t v) {
    out += std::to_string(v);
}

bool readDouble(std::string_view s, double& v) {
    if (s.empty())
        return false;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && end == s.data() + s.size() && std::isfinite(v);
}

bool readInt(std::string_view s, std::int32_t& v) {
    if (s.empty())
        return false;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && end == s.data() + s.size();
}

std::vector<std::string_view> split(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t from = 0;
    for (;;) {
        const std::size_t comma = line.find(',', from);
        out.push_back(line.substr(from, comma == std::string_view::npos ? std::string_view::npos : comma - from));
        if (comma == std::string_view::npos)
            return out;
        from = comma + 1;
    }
}

} // namespace

const char* traceCsvHeader() {
    return "t_s,x_mm,y_mm,z_mm,count_a,count_b,count_c,set_a,set_b,set_c";
}

void appendTraceCsvRow(std::string& out, const TraceRow& row) {
    appendNumber(out, row.tS, 4);
    for (int i = 0; i < 3; ++i) {
        out += ',';
        if (row.posMm)
            appendNumber(out, (*row.posMm)[i], 4);
    }
    for (std::int32_t c : row.counts) {
        out += ',';
        appendInt(out, c);
    }
    for (std::int32_t c : row.setpoints) {
        out += ',';
        appendInt(out, c);
    }
    out += '\n';
}

std::string traceCsv(const std::vector<TraceRow>& rows) {
    std::string out = traceCsvHeader();
    out += '\n';
    out.reserve(out.size() + rows.size() * 64);
    for (const TraceRow& r : rows)
        appendTraceCsvRow(out, r);
    return out;
}

TraceCsvRead readTraceCsv(const std::string& text, const std::string& file) {
    TraceCsvRead result;
    auto refuse = [&](int line, std::string field, std::string why) {
        result.rows.clear();
        result.error = Error{file, line, 0, std::move(field), std::move(why)};
        return result;
    };
    std::string_view rest(text);
    int lineNo = 0;
    bool header = false;
    while (!rest.empty()) {
        const std::size_t nl = rest.find('\n');
        std::string_view line = rest.substr(0, nl);
        rest = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);
        ++lineNo;
        if (!line.empty() && line.back() == '\r')
            line.remove_suffix(1);
        if (!header) {
            if (line != traceCsvHeader())
                return refuse(lineNo, "", std::string("the header is not '") + traceCsvHeader() + "'");
            header = true;
            continue;
        }
        if (line.empty())
            return refuse(lineNo, "", "an empty row");
        const std::vector<std::string_view> f = split(line);
        if (f.size() != kFields)
            return refuse(lineNo, "",
                          "expected " + std::to_string(kFields) + " fields, got " + std::to_string(f.size()));
        TraceRow row;
        if (!readDouble(f[0], row.tS))
            return refuse(lineNo, kFieldNames[0], "not a finite number: '" + std::string(f[0]) + "'");
        if (!result.rows.empty() && !(row.tS > result.rows.back().tS))
            return refuse(lineNo, kFieldNames[0],
                          "not after the previous row's " + formatNumber(result.rows.back().tS, 4));
        const bool unknown = f[1].empty() && f[2].empty() && f[3].empty();
        if (!unknown) {
            Eigen::Vector3d p;
            for (int i = 0; i < 3; ++i)
                if (!readDouble(f[std::size_t(1 + i)], p[i]))
                    return refuse(lineNo, kFieldNames[1 + i],
                                  "not a finite number: '" + std::string(f[std::size_t(1 + i)]) +
                                      "' (x, y and z are all numbers, or all empty when unknown)");
            row.posMm = p;
        }
        for (int i = 0; i < 6; ++i) {
            std::int32_t& v = i < 3 ? row.counts[std::size_t(i)] : row.setpoints[std::size_t(i - 3)];
            if (!readInt(f[std::size_t(4 + i)], v))
                return refuse(lineNo, kFieldNames[4 + i],
                              "not a whole number of counts: '" + std::string(f[std::size_t(4 + i)]) + "'");
        }
        result.rows.push_back(row);
    }
    if (!header)
        return refuse(0, "", "empty file: no header row");
    return result;
}

TraceCsvRead readTraceCsvFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        TraceCsvRead r;
        r.error = Error{path, 0, 0, "", "cannot read the file"};
        return r;
    }
    std::ostringstream s;
    s << in.rdbuf();
    return readTraceCsv(s.str(), path);
}

std::vector<TraceSample> knownSamples(const std::vector<TraceRow>& rows) {
    std::vector<TraceSample> out;
    out.reserve(rows.size());
    for (const TraceRow& r : rows)
        if (r.posMm)
            out.push_back({r.tS, *r.posMm});
    return out;
}

} // namespace delta

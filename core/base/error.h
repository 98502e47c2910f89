// Error: a problem with input, where it is (file, line, column, field) and why; core's error type for readers.
#pragma once

#include <string>
#include <vector>

namespace delta {

struct Error {
    std::string file;  // the file or source name ("robot.json", "<text>"); empty when none is concerned
    int line = 0;      // 1-based; 0 when not known (a JSON value) or the whole file is concerned
    int column = 0;    // 1-based; 0 when not known
    std::string field; // the field's path ("columns.C.linkMm", "shapes[2].radiusMm"); empty when none
    std::string why;

    // Where: "file:line:column: field", leaving out the parts that are not known.
    std::string place() const {
        std::string s = file;
        if (line > 0)
            s += ":" + std::to_string(line) + (column > 0 ? ":" + std::to_string(column) : std::string());
        if (!field.empty())
            s += (s.empty() ? "" : ": ") + field;
        return s;
    }
    // What a user reads: "file:line:column: field: why".
    std::string toString() const {
        const std::string p = place();
        return p.empty() ? why : p + ": " + why;
    }
    bool operator==(const Error&) const = default;
};

// Every error's toString(), one a line (for messages and exceptions at the edges).
inline std::string formatErrors(const std::vector<Error>& errors) {
    std::string out;
    for (const Error& e : errors) {
        if (!out.empty())
            out += '\n';
        out += e.toString();
    }
    return out;
}

} // namespace delta

// The command text of a G-code line as the firmware gets it.
#include "core/program/command_text.h"

#include <cctype>

namespace delta {

namespace {
bool blank(char c) {
    return c == ' ' || c == '\t' || c == '\r';
}
} // namespace

std::string cleanCommand(std::string_view line) {
    std::string out;
    out.reserve(line.size());
    int paren = 0;
    for (char c : line) {
        if (c == ';')
            break;
        if (c == '(') {
            ++paren;
            continue;
        }
        if (c == ')' && paren > 0) {
            --paren;
            continue;
        }
        if (paren == 0)
            out += c;
    }
    std::size_t begin = 0, end = out.size();
    while (begin < end && blank(out[begin]))
        ++begin;
    while (end > begin && blank(out[end - 1]))
        --end;
    return out.substr(begin, end - begin);
}

std::string jobCommand(std::string_view line) {
    std::string c = cleanCommand(line);
    if (!c.empty() && (c[0] == 'N' || c[0] == 'n') && c.size() > 1 && std::isdigit(static_cast<unsigned char>(c[1]))) {
        std::size_t i = 1;
        while (i < c.size() && std::isdigit(static_cast<unsigned char>(c[i])))
            ++i;
        while (i < c.size() && c[i] == ' ')
            ++i;
        c.erase(0, i);
    }
    if (const std::size_t star = c.rfind('*'); star != std::string::npos)
        c.erase(star);
    while (!c.empty() && c.back() == ' ')
        c.pop_back();
    return c;
}

} // namespace delta

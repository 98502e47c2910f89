// The strict JSON reader declared in json_reader.h.
#include "core/base/json_reader.h"

#include <regex>

namespace delta::jsonread {

std::string Reader::typeName(const nlohmann::json& v) {
    if (v.is_null())
        return "null";
    if (v.is_boolean())
        return "a boolean";
    if (v.is_string())
        return "a string";
    if (v.is_array())
        return "an array";
    if (v.is_object())
        return "an object";
    return "a number";
}

void Reader::keys(const nlohmann::json& obj, const std::string& path, std::initializer_list<const char*> allowed) {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        bool known = false;
        for (const char* a : allowed)
            known = known || it.key() == a;
        if (!known)
            error(join(path, it.key()), "unknown key");
    }
}

const nlohmann::json* Reader::find(const nlohmann::json& obj, const char* key, const std::string& path, bool required) {
    const auto it = obj.find(key);
    if (it != obj.end())
        return &*it;
    if (required)
        error(join(path, key), "missing");
    return nullptr;
}

bool Reader::number(const nlohmann::json& obj, const char* key, const std::string& path, double& out, bool required) {
    const nlohmann::json* v = find(obj, key, path, required);
    if (!v)
        return false;
    if (!v->is_number()) {
        error(join(path, key), "must be a number, got " + typeName(*v));
        return false;
    }
    out = v->get<double>();
    return true;
}

bool Reader::integer(const nlohmann::json& obj, const char* key, const std::string& path, int& out, bool required) {
    const nlohmann::json* v = find(obj, key, path, required);
    if (!v)
        return false;
    if (!v->is_number_integer()) {
        error(join(path, key), "must be an integer, got " + (v->is_number() ? v->dump() : typeName(*v)));
        return false;
    }
    const auto i = v->get<long long>();
    if (i < -1000000 || i > 1000000) {
        error(join(path, key), "is out of range: " + v->dump());
        return false;
    }
    out = int(i);
    return true;
}

bool Reader::count(const nlohmann::json& obj, const char* key, const std::string& path, std::uint64_t& out,
                   bool required) {
    const nlohmann::json* v = find(obj, key, path, required);
    if (!v)
        return false;
    if (!v->is_number_unsigned()) {
        error(join(path, key), "must be a whole number >= 0, got " + (v->is_number() ? v->dump() : typeName(*v)));
        return false;
    }
    out = v->get<std::uint64_t>();
    return true;
}

bool Reader::boolean(const nlohmann::json& obj, const char* key, const std::string& path, bool& out, bool required) {
    const nlohmann::json* v = find(obj, key, path, required);
    if (!v)
        return false;
    if (!v->is_boolean()) {
        error(join(path, key), "must be true or false, got " + typeName(*v));
        return false;
    }
    out = v->get<bool>();
    return true;
}

bool Reader::string(const nlohmann::json& obj, const char* key, const std::string& path, std::string& out,
                    bool required) {
    const nlohmann::json* v = find(obj, key, path, required);
    if (!v)
        return false;
    if (!v->is_string()) {
        error(join(path, key), "must be a string, got " + typeName(*v));
        return false;
    }
    out = v->get<std::string>();
    return true;
}

const nlohmann::json* Reader::object(const nlohmann::json& obj, const char* key, const std::string& path,
                                     bool nullable) {
    const nlohmann::json* v = find(obj, key, path, true);
    if (!v || (nullable && v->is_null()))
        return nullptr;
    if (!v->is_object()) {
        error(join(path, key),
              std::string("must be an object") + (nullable ? " or null" : "") + ", got " + typeName(*v));
        return nullptr;
    }
    return v;
}

bool Reader::header(const nlohmann::json& doc, const char* format, int currentVersion) {
    std::string f;
    if (!string(doc, "format", "", f, true))
        return false;
    if (f != format) {
        error("format", "is '" + f + "', expected '" + format + "'");
        return false;
    }
    const auto it = doc.find("version");
    if (it == doc.end() || !it->is_number_integer()) {
        error("version", "missing or not a whole number");
        return false;
    }
    const int v = it->get<int>();
    if (v < 1 || v > currentVersion) {
        error("version",
              std::to_string(v) + " is not a version this program reads (1.." + std::to_string(currentVersion) + ")");
        return false;
    }
    return true;
}

nlohmann::json Reader::parse(const std::string& text) {
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        // "[json.exception.parse_error.101] parse error at line 3, column 5: syntax error ..." → line, column, text.
        static const std::regex re(R"(line (\d+), column (\d+): (.*))");
        std::cmatch m;
        if (std::regex_search(e.what(), m, re)) {
            errors_.push_back(
                {source_, std::stoi(m[1].str()), std::stoi(m[2].str()), "", "invalid JSON: " + m[3].str()});
            return nullptr;
        }
        // Otherwise count the lines up to the byte offset the parser reports (1-based).
        int line = 1, column = 0;
        for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
            if (text[i] == '\n') {
                ++line;
                column = 0;
            } else {
                ++column;
            }
        }
        errors_.push_back({source_, line, column + 1, "", std::string("invalid JSON: ") + e.what()});
        return nullptr;
    }
}

nlohmann::json Reader::document(const std::string& text, const char* format, int currentVersion) {
    nlohmann::json doc = parse(text);
    if (!ok())
        return nullptr;
    if (!doc.is_object()) {
        error("", "the document must be a JSON object, got " + typeName(doc));
        return nullptr;
    }
    if (!header(doc, format, currentVersion))
        return nullptr;
    return doc;
}

} // namespace delta::jsonread

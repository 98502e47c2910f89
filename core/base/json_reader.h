// Strict reading of JSON job documents (nlohmann_json): typed fields, unknown keys refused, every problem with its
// path.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <initializer_list>
#include <string>
#include <vector>

namespace delta::jsonread {

// Collects "<source>: <path>: <message>" for each problem.
class Reader {
public:
    Reader(std::vector<std::string>& errors, std::string source) : errors_(errors), source_(std::move(source)) {}

    void error(const std::string& path, const std::string& message) {
        errors_.push_back(source_ + ": " + (path.empty() ? "" : path + ": ") + message);
    }
    bool ok() const { return errors_.empty(); }

    static std::string join(const std::string& path, const std::string& key) {
        return path.empty() ? key : path + "." + key;
    }

    // Every key of `obj` must be one of `allowed`.
    void keys(const nlohmann::json& obj, const std::string& path, std::initializer_list<const char*> allowed) {
        for (auto it = obj.begin(); it != obj.end(); ++it) {
            bool known = false;
            for (const char* a : allowed)
                known = known || it.key() == a;
            if (!known)
                error(join(path, it.key()), "unknown key");
        }
    }

    bool number(const nlohmann::json& obj, const char* key, const std::string& path, double& out, bool required) {
        const auto it = obj.find(key);
        if (it == obj.end()) {
            if (required)
                error(join(path, key), "missing");
            return false;
        }
        if (!it->is_number()) {
            error(join(path, key), "must be a number");
            return false;
        }
        out = it->get<double>();
        return true;
    }
    bool boolean(const nlohmann::json& obj, const char* key, const std::string& path, bool& out) {
        const auto it = obj.find(key);
        if (it == obj.end())
            return false;
        if (!it->is_boolean()) {
            error(join(path, key), "must be true or false");
            return false;
        }
        out = it->get<bool>();
        return true;
    }
    bool string(const nlohmann::json& obj, const char* key, const std::string& path, std::string& out, bool required) {
        const auto it = obj.find(key);
        if (it == obj.end()) {
            if (required)
                error(join(path, key), "missing");
            return false;
        }
        if (!it->is_string()) {
            error(join(path, key), "must be a string");
            return false;
        }
        out = it->get<std::string>();
        return true;
    }
    template <int N> bool vector(const nlohmann::json& v, const std::string& path, Eigen::Matrix<double, N, 1>& out) {
        if (!v.is_array() || v.size() != N) {
            error(path, "must be an array of " + std::to_string(N) + " numbers");
            return false;
        }
        for (int i = 0; i < N; ++i) {
            if (!v[static_cast<std::size_t>(i)].is_number()) {
                error(path, "must be an array of " + std::to_string(N) + " numbers");
                return false;
            }
            out[i] = v[static_cast<std::size_t>(i)].get<double>();
        }
        return true;
    }
    template <int N>
    bool vector(const nlohmann::json& obj, const char* key, const std::string& path, Eigen::Matrix<double, N, 1>& out) {
        const auto it = obj.find(key);
        if (it == obj.end()) {
            error(join(path, key), "missing");
            return false;
        }
        return vector<N>(*it, join(path, key), out);
    }

    // The document header: "format" must be `format`, "version" 1..current.
    bool header(const nlohmann::json& doc, const char* format, int currentVersion) {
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
            error("version", std::to_string(v) + " is not a version this program reads (1.." +
                                 std::to_string(currentVersion) + ")");
            return false;
        }
        return true;
    }

private:
    std::vector<std::string>& errors_;
    std::string source_;
};

// Parses `text`; on a syntax error reports it (with nlohmann's byte position) and returns null.
inline nlohmann::json parse(const std::string& text, Reader& r) {
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        r.error("", std::string("not valid JSON: ") + e.what());
        return nullptr;
    }
}

// A versioned document: `text` parsed, a JSON object, its header format `format` and version
// 1..currentVersion. Null (with the problem reported) otherwise.
inline nlohmann::json document(const std::string& text, Reader& r, const char* format, int currentVersion) {
    nlohmann::json doc = parse(text, r);
    if (!r.ok())
        return nullptr;
    if (!doc.is_object()) {
        r.error("", "the document must be a JSON object");
        return nullptr;
    }
    if (!r.header(doc, format, currentVersion))
        return nullptr;
    return doc;
}

} // namespace delta::jsonread

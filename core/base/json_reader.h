// The strict JSON reader of core (nlohmann_json): typed fields, unknown keys refused, every problem as an Error with
// the file, the line and column (syntax errors) or the field's path ("columns.C.linkMm"), and why.
#pragma once

#include "core/base/error.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace delta::jsonread {

// Collects the problems of one document; paths join keys with '.' and indices as "[i]".
class Reader {
public:
    explicit Reader(std::string source) : source_(std::move(source)) {}

    void error(const std::string& path, const std::string& why) { errors_.push_back({source_, 0, 0, path, why}); }
    bool ok() const { return errors_.empty(); }
    const std::vector<Error>& errors() const { return errors_; }

    static std::string join(const std::string& path, const std::string& key) {
        return path.empty() ? key : path + "." + key;
    }
    static std::string index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }
    // "a string", "an array", "null", ... for "got ..." in messages.
    static std::string typeName(const nlohmann::json& v);

    // Every key of `obj` must be one of `allowed`.
    void keys(const nlohmann::json& obj, const std::string& path, std::initializer_list<const char*> allowed);

    // The typed readers: false (with an error) when the key is missing and required, or of
    // another type; `out` is written only on success.
    bool number(const nlohmann::json& obj, const char* key, const std::string& path, double& out, bool required);
    bool integer(const nlohmann::json& obj, const char* key, const std::string& path, int& out, bool required);
    // A count: a whole number >= 0 (up to 2^64 - 1).
    bool count(const nlohmann::json& obj, const char* key, const std::string& path, std::uint64_t& out, bool required);
    bool boolean(const nlohmann::json& obj, const char* key, const std::string& path, bool& out, bool required = false);
    bool string(const nlohmann::json& obj, const char* key, const std::string& path, std::string& out, bool required);
    // An object-valued key: its value, or null (with an error when missing or not an object;
    // without one when the value is null and `nullable`).
    const nlohmann::json* object(const nlohmann::json& obj, const char* key, const std::string& path,
                                 bool nullable = false);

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
    bool header(const nlohmann::json& doc, const char* format, int currentVersion);

    // Parses `text`; on a syntax error reports it at its line and column ("invalid JSON: ...") and
    // returns null.
    nlohmann::json parse(const std::string& text);
    // A versioned document: `text` parsed, a JSON object, its header format `format` and version
    // 1..currentVersion. Null (with the problem reported) otherwise.
    nlohmann::json document(const std::string& text, const char* format, int currentVersion);

private:
    const nlohmann::json* find(const nlohmann::json& obj, const char* key, const std::string& path, bool required);

    std::vector<Error> errors_;
    std::string source_;
};

} // namespace delta::jsonread

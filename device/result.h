// Result: success, or a refusal/failure with the reason a person reads.
#pragma once

#include <QString>

#include <utility>

namespace delta::device {

class Result {
public:
    Result() = default; // success
    static Result success() { return {}; }
    // Success with a note for the person (what was done).
    static Result success(QString message) {
        Result r;
        r.message_ = std::move(message);
        return r;
    }
    static Result failure(QString message) {
        Result r;
        r.ok_ = false;
        r.message_ = std::move(message);
        return r;
    }
    bool ok() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const QString& message() const { return message_; }

private:
    bool ok_ = true;
    QString message_;
};

} // namespace delta::device

// Result: success, or a refusal/failure with the reason a person reads.
#pragma once

#include <QString>

#include <utility>

namespace delta::device {

// What kind of failure a Result is: what a caller decides on (an exit code, whether to retry) without
// reading the message, which is for the person.
enum class Failure {
    None,             // success
    Other,            // a failure not classified below (a file, a parse, a device error)
    Refused,          // the robot's state refuses it: not connected, busy, in alarm, not homed, no capability
    OutsideWorkspace, // the target (or the straight line to it) is outside the workspace; nothing was sent
    BadArgument,      // a value outside its range (a column, a feed, an angle); nothing was sent
};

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
    static Result failure(QString message, Failure kind = Failure::Other) {
        Result r;
        r.ok_ = false;
        r.kind_ = kind == Failure::None ? Failure::Other : kind;
        r.message_ = std::move(message);
        return r;
    }
    bool ok() const { return ok_; }
    Failure kind() const { return kind_; }
    explicit operator bool() const { return ok_; }
    const QString& message() const { return message_; }

private:
    bool ok_ = true;
    Failure kind_ = Failure::None;
    QString message_;
};

} // namespace delta::device

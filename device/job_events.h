// JobEvents: what the program itself asks for while a job streams (core/program/cam_lines.h, CamEvent), and the
// hold's own state. A message (M117) is shown once the robot has done the commands before it; a program pause
// (M0/M1) stops the feeding after the pause's M400, and once that M400 came back (the robot finished every move
// before it) the streamer holds the feed (JobStreamer::pause) until the user resumes; the program end (M2/M30) is the
// streamer's (nothing after it is read). Kept apart from JobStreamer so that its state machine stays one concern.
#pragma once

#include <QString>

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

namespace delta::device {

class JobEvents {
public:
    struct Message {
        std::uint64_t line = 0;
        QString text;
    };
    struct Pause {
        std::uint64_t line = 0;
        QString code; // "M0", "M1"
        QString text; // the line's comment (may be empty)
    };

    void reset();
    // One command of the job handed on (sent or, on a resume, skipped as done).
    void fed() { ++fed_; }
    // A message of source line `line`, due once every command handed on before it is done.
    void addMessage(std::uint64_t line, QString text);
    // The messages due now that `commandsDone` of the job's commands are done (in order); `all`: every one left.
    std::vector<Message> due(std::uint64_t commandsDone, bool all = false);

    // The feeding stops at a program pause whose M400 went out with id `id`.
    void stopAt(std::uint64_t id, Pause pause);
    bool stopped() const { return stopId_ != 0 || held_.has_value(); }
    // The reply to command `id`: the pause it ends, when it is the pause's M400 (the robot finished what came before).
    std::optional<Pause> reached(std::uint64_t id);
    // The program pause the robot holds at (after reached(), until resumed()).
    const std::optional<Pause>& held() const { return held_; }
    void resumed() { held_.reset(); }

    // The hold (a user's or a program's): Finishing when it came with nothing left to send, and whether the resume
    // was sent (the streamer goes on once the firmware took it).
    bool holdFromFinishing = false;
    bool resumeSent = false;

private:
    std::uint64_t fed_ = 0;
    std::deque<std::pair<std::uint64_t, Message>> messages_; // the commands handed on before each
    std::uint64_t stopId_ = 0;
    Pause stop_;
    std::optional<Pause> held_;
};

} // namespace delta::device

// JobFailure: what kind of failure ended a job (or the homing before it), for a caller that decides on it (deltactl's
// exit code, whether a resume may follow) without reading the message, which is for the person.
#pragma once

#include <QMetaType>

namespace delta::device {

enum class JobFailure {
    Refused,           // the firmware refused a line (or it could not be sent), or the robot's state refused it
    Alarm,             // the robot raised an alarm
    LinkLost,          // the link dropped and did not come back
    FirmwareRestarted, // the board reset during the job (what ran is known up to its last report)
    Stalled,           // the robot finished nothing for longer than the commands in flight may take
};

} // namespace delta::device

Q_DECLARE_METATYPE(delta::device::JobFailure)

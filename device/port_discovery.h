// Port discovery: USB serial ports, running deltasim ptys, and the in-process simulated robot.
#pragma once

#include <QList>
#include <QString>

namespace delta::device {

struct PortInfo {
    enum class Kind { Simulated, Usb, Serial, Deltasim };
    Kind kind = Kind::Serial;
    QString id;          // what --port takes: "sim", or a path
    QString label;       // for a menu: "Simulated robot", "Arduino Due (ttyACM0)", "deltasim (/tmp/deltasim-1)"
    QString description; // extra detail: manufacturer, serial number, link target
};

const char* portKindName(PortInfo::Kind kind);

// The id of the in-process simulated robot.
inline const QString kSimulatedPortId = QStringLiteral("sim");

// Where running deltasim ptys are looked for: links named "deltasim-*" in /tmp and in
// $XDG_RUNTIME_DIR (start deltasim with `--link /tmp/deltasim-<name>` to be found).
QStringList deltasimLinkDirectories();

// Every port, in this order: the simulated robot (always present, even without the host
// simulator built in, then marked unavailable in its description), USB serial ports, running
// deltasim links (only links whose pty still exists), other serial ports with a known driver.
QList<PortInfo> discoverPorts();

// True when the in-process simulated robot is built into this program.
bool simulatedRobotAvailable();

} // namespace delta::device

// Port discovery: QSerialPortInfo for hardware, a directory scan for deltasim links.
#include "device/port_discovery.h"

#include <QDir>
#include <QFileInfo>
#include <QSerialPortInfo>

namespace delta::device {

const char* portKindName(PortInfo::Kind kind) {
    switch (kind) {
    case PortInfo::Kind::Simulated:
        return "simulated";
    case PortInfo::Kind::Usb:
        return "usb";
    case PortInfo::Kind::Serial:
        return "serial";
    case PortInfo::Kind::Deltasim:
        return "deltasim";
    }
    return "serial";
}

bool simulatedRobotAvailable() {
#ifdef DELTA_HAVE_SIM_ROBOT
    return true;
#else
    return false;
#endif
}

QStringList deltasimLinkDirectories() {
    QStringList dirs{QStringLiteral("/tmp")};
    const QString runtime = qEnvironmentVariable("XDG_RUNTIME_DIR");
    if (!runtime.isEmpty() && runtime != QLatin1String("/tmp"))
        dirs << runtime;
    return dirs;
}

QList<PortInfo> discoverPorts() {
    QList<PortInfo> out;
    out.append({PortInfo::Kind::Simulated, kSimulatedPortId, QStringLiteral("Simulated robot"),
                simulatedRobotAvailable() ? QStringLiteral("firmware core and plant model in this program")
                                          : QStringLiteral("not built into this program")});

    QList<PortInfo> other;
    for (const QSerialPortInfo& info : QSerialPortInfo::availablePorts()) {
        PortInfo p;
        p.id = info.systemLocation();
        const bool usb = info.hasVendorIdentifier() || info.portName().startsWith(QLatin1String("ttyUSB")) ||
                         info.portName().startsWith(QLatin1String("ttyACM"));
        p.kind = usb ? PortInfo::Kind::Usb : PortInfo::Kind::Serial;
        const QString what = !info.description().isEmpty() ? info.description() : info.manufacturer();
        p.label = what.isEmpty() ? info.portName() : QStringLiteral("%1 (%2)").arg(what, info.portName());
        QStringList detail;
        if (!info.manufacturer().isEmpty())
            detail << info.manufacturer();
        if (info.hasVendorIdentifier())
            detail << QStringLiteral("%1:%2")
                          .arg(info.vendorIdentifier(), 4, 16, QLatin1Char('0'))
                          .arg(info.productIdentifier(), 4, 16, QLatin1Char('0'));
        if (!info.serialNumber().isEmpty())
            detail << QStringLiteral("serial %1").arg(info.serialNumber());
        p.description = detail.join(QStringLiteral(", "));
        // Plain ttyS* without a driver behind them are listed by Linux whether or not a UART
        // exists; show them only when something describes them.
        if (usb)
            out.append(p);
        else if (!p.description.isEmpty())
            other.append(p);
    }

    for (const QString& dirPath : deltasimLinkDirectories()) {
        const QDir dir(dirPath);
        const QFileInfoList links = dir.entryInfoList({QStringLiteral("deltasim-*")},
                                                      QDir::System | QDir::Files | QDir::NoDotAndDotDot, QDir::Name);
        for (const QFileInfo& fi : links) {
            if (!fi.isSymLink())
                continue;
            const QString target = fi.symLinkTarget();
            if (target.isEmpty() || !QFileInfo::exists(target))
                continue; // a stale link left by a deltasim that has exited
            out.append({PortInfo::Kind::Deltasim, fi.absoluteFilePath(),
                        QStringLiteral("deltasim (%1)").arg(fi.fileName()), QStringLiteral("pty %1").arg(target)});
        }
    }
    out.append(other);
    return out;
}

} // namespace delta::device

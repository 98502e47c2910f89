// Transport: a byte pipe to a robot (serial port, pty, or the in-process simulated robot).
#pragma once

#include "device/result.h"

#include <QByteArray>
#include <QObject>
#include <QString>

namespace delta::device {

class Transport : public QObject {
    Q_OBJECT
public:
    using QObject::QObject;
    ~Transport() override;

    // Opens the link. Synchronous; the failure message names the cause (permission and the
    // group to join, port busy, device vanished, ...).
    virtual Result open() = 0;
    virtual void close() = 0;
    virtual bool isOpen() const = 0;
    // Queues bytes for sending, in order; never blocks.
    virtual void write(const QByteArray& bytes) = 0;
    // What the transport is connected to, for messages ("/dev/ttyACM0 at 115200 baud").
    virtual QString description() const = 0;
    // Bytes per second the link can carry (0 when unlimited, e.g. an unpaced pty).
    virtual double wireBytesPerSecond() const { return 0; }
    // True when opening the link resets the board (an Arduino's DTR): wait for its banner first.
    virtual bool resetsOnOpen() const { return false; }

signals:
    void dataReceived(const QByteArray& bytes);
    // The open link failed (device unplugged, pty closed). The transport is closed afterwards.
    void linkLost(const QString& reason);
};

} // namespace delta::device

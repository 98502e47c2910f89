// SerialTransport: QSerialPort on a real port, a pty, or a symlink to either.
#pragma once

#include "device/transport.h"

#include <QSerialPort>

namespace delta::device {

class SerialTransport : public Transport {
    Q_OBJECT
public:
    explicit SerialTransport(QString path, qint32 baud = 115200, QObject* parent = nullptr);
    ~SerialTransport() override;

    Result open() override;
    void close() override;
    bool isOpen() const override;
    void write(const QByteArray& bytes) override;
    QString description() const override;
    double wireBytesPerSecond() const override;
    bool resetsOnOpen() const override;

    const QString& path() const { return path_; }
    qint32 baud() const { return baud_; }

    // Why `path` cannot be opened read-write by this process, from the file system alone
    // (missing, dangling link, no permission with the owning group named); empty when it can.
    static QString diagnoseAccess(const QString& path);

private:
    void onReadyRead();
    void onError(QSerialPort::SerialPortError error);

    QString path_;
    qint32 baud_;
    QSerialPort port_;
    bool lost_ = false;
};

} // namespace delta::device

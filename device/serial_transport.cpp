// SerialTransport: QSerialPort with open errors that name their cause.
#include "device/serial_transport.h"

#include <QFileInfo>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

namespace delta::device {

SerialTransport::SerialTransport(QString path, qint32 baud, QObject* parent)
    : Transport(parent), path_(std::move(path)), baud_(baud) {
    connect(&port_, &QSerialPort::readyRead, this, &SerialTransport::onReadyRead);
    connect(&port_, &QSerialPort::errorOccurred, this, &SerialTransport::onError);
}

SerialTransport::~SerialTransport() {
    port_.close();
}

QString SerialTransport::diagnoseAccess(const QString& path) {
    const QByteArray p = path.toLocal8Bit();
    struct stat ls {};
    if (::lstat(p.constData(), &ls) != 0)
        return QStringLiteral("no such device %1 (unplugged, or the simulator that made it is not running?)").arg(path);
    if (S_ISLNK(ls.st_mode)) {
        char target[PATH_MAX + 1] = {};
        const ssize_t n = ::readlink(p.constData(), target, PATH_MAX);
        struct stat ts {};
        if (::stat(p.constData(), &ts) != 0)
            return QStringLiteral("%1 links to %2, which no longer exists (the program that made the link, "
                                  "e.g. deltasim, has exited)")
                .arg(path, n > 0 ? QString::fromLocal8Bit(target, int(n)) : QStringLiteral("?"));
    }
    if (::access(p.constData(), R_OK | W_OK) != 0 && errno == EACCES) {
        struct stat st {};
        ::stat(p.constData(), &st);
        const group* g = ::getgrgid(st.st_gid);
        const passwd* o = ::getpwuid(st.st_uid);
        const QString groupName = g ? QString::fromLocal8Bit(g->gr_name) : QString::number(st.st_gid);
        return QStringLiteral("permission denied on %1 (owner %2, group %3, mode %4): add your user to the "
                              "group '%3' (sudo usermod -aG %3 $USER) and log in again")
            .arg(path, o ? QString::fromLocal8Bit(o->pw_name) : QString::number(st.st_uid), groupName,
                 QString::number(st.st_mode & 0777, 8));
    }
    return {};
}

Result SerialTransport::open() {
    lost_ = false;
    if (port_.isOpen())
        return Result::success();
    if (const QString why = diagnoseAccess(path_); !why.isEmpty())
        return Result::failure(why);
    // QSerialPort takes a name or a path; a symlink is resolved so that the lock file and the
    // system location are those of the real device.
    const QString real = QFileInfo(path_).canonicalFilePath();
    port_.setPortName(real.isEmpty() ? path_ : real);
    port_.setBaudRate(baud_);
    port_.setDataBits(QSerialPort::Data8);
    port_.setParity(QSerialPort::NoParity);
    port_.setStopBits(QSerialPort::OneStop);
    port_.setFlowControl(QSerialPort::NoFlowControl);
    if (port_.open(QIODevice::ReadWrite)) {
        port_.clearError();
        return Result::success();
    }
    const auto err = port_.error();
    const QString detail = port_.errorString();
    port_.clearError();
    switch (err) {
    case QSerialPort::DeviceNotFoundError:
        return Result::failure(QStringLiteral("no such device %1 (unplugged?): %2").arg(path_, detail));
    case QSerialPort::PermissionError:
        // Access itself was checked above, so this is the port's lock or exclusive mode.
        return Result::failure(
            QStringLiteral("%1 is busy: another program has it open (close it, or pick another port): %2")
                .arg(path_, detail));
    case QSerialPort::UnsupportedOperationError:
        return Result::failure(QStringLiteral("%1 is not a serial port or pty: %2").arg(path_, detail));
    default:
        return Result::failure(QStringLiteral("cannot open %1: %2").arg(path_, detail));
    }
}

void SerialTransport::close() {
    if (port_.isOpen())
        port_.close();
}

bool SerialTransport::isOpen() const {
    return port_.isOpen();
}

void SerialTransport::write(const QByteArray& bytes) {
    if (port_.isOpen())
        port_.write(bytes);
}

QString SerialTransport::description() const {
    return QStringLiteral("%1 at %2 baud").arg(path_).arg(baud_);
}

double SerialTransport::wireBytesPerSecond() const {
    return baud_ / 10.0;
} // 8N1: 10 bits a byte

bool SerialTransport::resetsOnOpen() const {
    // A pty (deltasim, a proxy) has no board behind it to reset.
    const QString real = QFileInfo(path_).canonicalFilePath();
    return !(real.startsWith(QLatin1String("/dev/pts/")) || real.startsWith(QLatin1String("/dev/ptmx")));
}

void SerialTransport::onReadyRead() {
    const QByteArray bytes = port_.readAll();
    if (!bytes.isEmpty())
        emit dataReceived(bytes);
}

void SerialTransport::onError(QSerialPort::SerialPortError error) {
    if (error == QSerialPort::NoError || lost_ || !port_.isOpen())
        return;
    if (error == QSerialPort::ResourceError || error == QSerialPort::DeviceNotFoundError) {
        lost_ = true;
        const QString why = QStringLiteral("link to %1 lost: %2").arg(path_, port_.errorString());
        port_.clearError();
        port_.close();
        emit linkLost(why);
    }
}

} // namespace delta::device

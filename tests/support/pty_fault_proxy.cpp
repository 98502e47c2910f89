// PtyFaultProxy: byte forwarding between two ptys with seeded faults and link bounces.
#include "pty_fault_proxy.h"

#include <QFile>
#include <QTimer>

#include <cerrno>
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

namespace {
// Every descriptor the proxy holds is close-on-exec: a client started by the test (QProcess forks
// and execs) must not inherit the proxy's end of the link, or closing that end would not hang up
// the client's side (the inherited master copy keeps the pty alive, silent).
void closeOnExec(int fd) {
    if (fd >= 0)
        ::fcntl(fd, F_SETFD, ::fcntl(fd, F_GETFD) | FD_CLOEXEC);
}

void makeRaw(int fd) {
    termios t{};
    if (tcgetattr(fd, &t) == 0) {
        cfmakeraw(&t);
        tcsetattr(fd, TCSANOW, &t);
    }
}
} // namespace

PtyFaultProxy::PtyFaultProxy(QString targetPty, QString linkPath, quint32 seed, QObject* parent)
    : QObject(parent), targetPath_(std::move(targetPty)), linkPath_(std::move(linkPath)), rng_(seed) {}

PtyFaultProxy::~PtyFaultProxy() {
    closeClientSide();
    targetNotifier_.reset();
    if (target_ >= 0)
        ::close(target_);
    QFile::remove(linkPath_);
}

bool PtyFaultProxy::start(QString* error) {
    target_ = ::open(targetPath_.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (target_ < 0) {
        *error = QStringLiteral("cannot open %1: %2").arg(targetPath_, QString::fromLocal8Bit(strerror(errno)));
        return false;
    }
    closeOnExec(target_);
    makeRaw(target_);
    targetNotifier_ = std::make_unique<QSocketNotifier>(target_, QSocketNotifier::Read);
    connect(targetNotifier_.get(), &QSocketNotifier::activated, this, [this] { pipe(target_, master_, false); });
    return openClientSide(error);
}

bool PtyFaultProxy::openClientSide(QString* error) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    closeOnExec(master_);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
        *error = QStringLiteral("cannot open a pty");
        return false;
    }
    const QString slavePath = QString::fromLocal8Bit(ptsname(master_));
    // Hold the slave open too, raw, so that nothing is echoed before the client sets its mode.
    slave_ = ::open(slavePath.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    makeRaw(slave_);
    makeRaw(master_);
    QFile::remove(linkPath_);
    if (!QFile::link(slavePath, linkPath_)) {
        *error = QStringLiteral("cannot link %1").arg(linkPath_);
        return false;
    }
    masterNotifier_ = std::make_unique<QSocketNotifier>(master_, QSocketNotifier::Read);
    connect(masterNotifier_.get(), &QSocketNotifier::activated, this, [this] { pipe(master_, target_, true); });
    return true;
}

void PtyFaultProxy::closeClientSide() {
    masterNotifier_.reset();
    if (slave_ >= 0)
        ::close(slave_);
    if (master_ >= 0)
        ::close(master_);
    slave_ = master_ = -1;
}

void PtyFaultProxy::bounce(int downMs) {
    ++bounces;
    closeClientSide();
    QFile::remove(linkPath_);
    QTimer::singleShot(downMs, this, [this] {
        QString error;
        openClientSide(&error);
    });
}

void PtyFaultProxy::silence(int ms) {
    mute_ = ms > 0;
    const int generation = ++muteGeneration_;
    if (ms > 0)
        QTimer::singleShot(ms, this, [this, generation] {
            if (generation == muteGeneration_)
                mute_ = false;
        });
}

void PtyFaultProxy::inject(const QByteArray& bytes) {
    if (target_ >= 0)
        (void)!::write(target_, bytes.constData(), std::size_t(bytes.size()));
}

QByteArray PtyFaultProxy::mangle(const char* data, int n, bool towardsTarget) {
    if (!(towardsTarget ? faults_.towardsTarget : faults_.towardsClient))
        return QByteArray(data, n);
    QByteArray out;
    out.reserve(n);
    for (int i = 0; i < n; ++i) {
        char c = data[i];
        const double u = rng_.generateDouble();
        if (u < faults_.dropPerByte) {
            ++dropped;
            continue;
        }
        if (u < faults_.dropPerByte + faults_.corruptPerByte) {
            ++corrupted;
            c = char(c ^ 0x20);
        }
        out += c;
    }
    return out;
}

void PtyFaultProxy::pipe(int from, int to, bool towardsTarget) {
    char buf[4096];
    for (;;) {
        const ssize_t n = ::read(from, buf, sizeof buf);
        if (n <= 0)
            return; // EAGAIN, or the client side has no reader (EIO): nothing to forward
        if (to < 0 || mute_)
            continue; // link down or silent: bytes are lost, as on an unplugged wire
        const QByteArray out = mangle(buf, int(n), towardsTarget);
        (towardsTarget ? bytesToTarget : bytesToClient) += out.size();
        qsizetype done = 0;
        while (done < out.size()) {
            const ssize_t w = ::write(to, out.constData() + done, std::size_t(out.size() - done));
            if (w <= 0) {
                if (errno == EAGAIN) {
                    usleep(200);
                    continue;
                }
                break;
            }
            done += w;
        }
    }
}

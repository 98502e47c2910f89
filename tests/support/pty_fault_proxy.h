// PtyFaultProxy: sits between a client and deltasim's pty on a pty of its own, corrupting and dropping bytes and
// closing/reopening the link on demand.
//
// Runs on the test's event loop (QSocketNotifier); the client must be asynchronous (it is).
#pragma once

#include <QObject>
#include <QRandomGenerator>
#include <QSocketNotifier>
#include <QString>

#include <memory>

class PtyFaultProxy : public QObject {
    Q_OBJECT
public:
    struct Faults {
        double corruptPerByte = 0; // each byte flipped (XOR 0x20) with this probability
        double dropPerByte = 0;    // each byte dropped with this probability
        bool towardsTarget = true; // the faults on the bytes to deltasim
        bool towardsClient = true; // and on those to the client
    };
    // targetPty: deltasim's pty; linkPath: the symlink the client opens.
    PtyFaultProxy(QString targetPty, QString linkPath, quint32 seed, QObject* parent = nullptr);
    ~PtyFaultProxy() override;
    bool start(QString* error);
    void setFaults(const Faults& f) { faults_ = f; }
    // Closes the client's side (the client sees its port fail) and, after `downMs`, offers a new
    // pty behind the same link.
    void bounce(int downMs);
    // Drops every byte both ways while the client's port stays open and quiet (a USB-serial
    // adapter whose board lost power): for `ms`, or until silence(0).
    void silence(int ms);
    // Writes bytes to deltasim as if the client had sent them (e.g. an out-of-band hold byte).
    void inject(const QByteArray& bytes);
    int corrupted = 0, dropped = 0, bounces = 0;
    qint64 bytesToClient = 0, bytesToTarget = 0; // forwarded, after the faults

private:
    bool openClientSide(QString* error);
    void closeClientSide();
    void pipe(int from, int to, bool towardsTarget);
    QByteArray mangle(const char* data, int n, bool towardsTarget);

    QString targetPath_, linkPath_;
    int target_ = -1, master_ = -1, slave_ = -1;
    std::unique_ptr<QSocketNotifier> targetNotifier_, masterNotifier_;
    Faults faults_;
    bool mute_ = false;
    int muteGeneration_ = 0;
    QRandomGenerator rng_;
};

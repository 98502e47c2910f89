// SignalPipe: POSIX signals (SIGTSTP, SIGCONT, SIGINT, SIGTERM) into the Qt event loop through a self-pipe and a
// QSocketNotifier.
//
// The handler only writes the signal's number to a pipe (async-signal-safe); the event loop reads
// it and emits raised(). stopSelf() stops the process as the default SIGTSTP would (the shell's job
// control then works as usual) and returns once it is continued.
#pragma once

#include <QObject>
#include <QSocketNotifier>

#include <initializer_list>
#include <memory>
#include <vector>

namespace delta::cli {

class SignalPipe : public QObject {
    Q_OBJECT
public:
    explicit SignalPipe(std::initializer_list<int> signalNumbers, QObject* parent = nullptr);
    ~SignalPipe() override; // the previous handlers back
    bool ok() const { return ok_; }
    // SIGTSTP with its default action (the process stops here), then this handler again.
    void stopSelf();

signals:
    void raised(int signo);

private:
    void onReadable();
    std::vector<int> signals_;
    std::unique_ptr<QSocketNotifier> notifier_;
    bool ok_ = false;
};

} // namespace delta::cli

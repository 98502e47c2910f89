// SignalPipe: a self-pipe per process, written by the signal handler, read in the event loop.
#include "app/deltactl/signal_pipe.h"

#include <cerrno>
#include <csignal>
#include <fcntl.h>
#include <unistd.h>

namespace delta::cli {

namespace {
int gPipe[2] = {-1, -1};

extern "C" void onSignal(int signo) {
    const int saved = errno;
    const unsigned char b = static_cast<unsigned char>(signo);
    [[maybe_unused]] const ssize_t n = ::write(gPipe[1], &b, 1);
    errno = saved;
}

void install(int signo, void (*handler)(int)) {
    struct sigaction sa {};
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(signo, &sa, nullptr);
}
} // namespace

SignalPipe::SignalPipe(std::initializer_list<int> signalNumbers, QObject* parent)
    : QObject(parent), signals_(signalNumbers) {
    if (gPipe[0] < 0) {
        if (::pipe(gPipe) != 0)
            return;
        for (int fd : gPipe) {
            fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
            fcntl(fd, F_SETFD, FD_CLOEXEC);
        }
    }
    notifier_ = std::make_unique<QSocketNotifier>(gPipe[0], QSocketNotifier::Read);
    connect(notifier_.get(), &QSocketNotifier::activated, this, &SignalPipe::onReadable);
    for (int s : signals_)
        install(s, onSignal);
    ok_ = true;
}

SignalPipe::~SignalPipe() {
    for (int s : signals_)
        install(s, SIG_DFL);
}

void SignalPipe::stopSelf() {
    install(SIGTSTP, SIG_DFL);
    ::raise(SIGTSTP); // stopped here until SIGCONT (`fg`, `bg`, kill -CONT)
    install(SIGTSTP, onSignal);
}

void SignalPipe::onReadable() {
    unsigned char b[16];
    for (;;) {
        const ssize_t n = ::read(gPipe[0], b, sizeof b);
        if (n <= 0)
            return;
        for (ssize_t i = 0; i < n; ++i)
            emit raised(b[i]);
    }
}

} // namespace delta::cli

// JobEvents: the program's messages and pauses while a job streams, and the hold's state.
#include "device/job_events.h"

namespace delta::device {

void JobEvents::reset() {
    *this = JobEvents{};
}

void JobEvents::addMessage(std::uint64_t line, QString text) {
    messages_.push_back({fed_, Message{line, std::move(text)}});
}

std::vector<JobEvents::Message> JobEvents::due(std::uint64_t commandsDone, bool all) {
    std::vector<Message> out;
    while (!messages_.empty() && (all || messages_.front().first <= commandsDone)) {
        out.push_back(std::move(messages_.front().second));
        messages_.pop_front();
    }
    return out;
}

void JobEvents::stopAt(std::uint64_t id, Pause pause) {
    stopId_ = id;
    stop_ = std::move(pause);
}

std::optional<JobEvents::Pause> JobEvents::reached(std::uint64_t id) {
    if (stopId_ == 0 || id != stopId_)
        return std::nullopt;
    stopId_ = 0;
    held_ = std::move(stop_);
    stop_ = Pause{};
    return held_;
}

} // namespace delta::device

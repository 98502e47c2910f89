// PlantSession: a host on the simulated robot's serial line (the firmware core on the plant), in simulated time.
#pragma once

#include <functional>
#include <string>

#include "firmware/sim/simulated_robot.h"

namespace delta::fw::test {

class PlantSession {
public:
    sim::SimulatedRobot robot;
    std::string out;               // every byte the firmware wrote
    std::function<void()> everyMs; // called after every simulated millisecond, when set

    PlantSession() { step(0.05); }
    void step(double seconds) {
        for (double t = 0; t < seconds - 1e-9; t += 0.001) {
            robot.advance(0.001);
            out += robot.readAll();
            if (everyMs)
                everyMs();
        }
    }
    // True when a line starting with "ok" was written at or after `from` (a line boundary).
    bool hasOk(size_t from) const {
        size_t p = from;
        while (p < out.size()) {
            const size_t e = out.find('\n', p);
            if (e == std::string::npos)
                return false;
            if (out.compare(p, 2, "ok") == 0)
                return true;
            p = e + 1;
        }
        return false;
    }
    // Sends one line and advances simulated time until its ok (or timeoutS); the output it produced.
    std::string command(const std::string& line, double timeoutS = 30) {
        const size_t from = out.size();
        robot.write(line + "\n");
        for (double t = 0; t < timeoutS && !hasOk(from); t += 0.01)
            step(0.01);
        return out.substr(from);
    }
    bool home() {
        const std::string r = command("G28", 180);
        return r.find("Error") == std::string::npos && hasOk(out.size() - r.size());
    }
};

} // namespace delta::fw::test

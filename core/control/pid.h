// The column PID in the firmware's form (Beauregard's improved PID), for offline step tests and autotune on the plant
// model.
//
// Same form as the firmware's control tick: fixed sample time; proportional on error; integral
// accumulated as ki·dt·error into a term clamped to the output limits (anti-windup, and gain
// changes are bumpless because the gain multiplies each new error, not the sum); derivative on
// measurement (no kick on set-point steps) through a first-order low-pass; output clamped.
// Units follow firmware/core/settings.h: counts in, PWM duty out (±255), kp [PWM/count],
// ki [PWM/(count·s)], kd [PWM/(count/s)]. The firmware computes in fixed point
// (firmware/core/pid.cpp); this model is the same arithmetic in double precision.
#pragma once

namespace delta::control {

struct PidGains {
    double kp = 0;
    double ki = 0;
    double kd = 0;
    bool operator==(const PidGains&) const = default;
};

struct PidConfig {
    double sampleS = 0.001;  // control tick
    double outputMin = -255; // PWM limits
    double outputMax = 255;
    double derivativeFilterHz = 30; // low-pass cut-off of the derivative on measurement (0: none); firmware default
    double frictionPwm = 0;         // static-friction compensation added in the direction of the output
};

class Pid {
public:
    Pid(const PidGains& gains, const PidConfig& config);

    // Bumpless (re)start from the current measurement and output.
    void reset(double measurement, double output = 0);
    void setGains(const PidGains& gains) { gains_ = gains; }
    const PidGains& gains() const { return gains_; }
    const PidConfig& config() const { return config_; }

    // One control tick: the output for set point and measurement [counts].
    double update(double setPoint, double measurement);

    double integral() const { return integral_; }

private:
    PidGains gains_;
    PidConfig config_;
    double integral_ = 0;
    double lastMeasurement_ = 0;
    double derivative_ = 0; // filtered d(measurement)/dt [counts/s]
    bool started_ = false;
};

} // namespace delta::control

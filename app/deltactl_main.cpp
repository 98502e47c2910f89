// deltactl: the command-line tool (kinematics, workspace; later the device commands).
#include "core/profile/robot_profile.h"

#include <cstdio>

int main() {
    std::puts("deltactl: not yet");
    return 0;
}

// Where the default profile lives: the installed share directory next to the executable, else the source tree.
#include "core/profile/robot_profile.h"

#include <filesystem>
#include <system_error>

namespace delta {

std::string defaultProfilePath() {
    namespace fs = std::filesystem;
    const char* file = "profiles/thesis-prototype.json";
    std::error_code ec;
    // Installed: <prefix>/bin/deltactl next to <prefix>/share/deltastudio (DELTA_BIN_TO_DATA_DIR).
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const fs::path installed = exe.parent_path() / DELTA_BIN_TO_DATA_DIR / file;
        if (fs::is_regular_file(installed, ec))
            return installed.lexically_normal().string();
    }
    const fs::path source = fs::path(DELTA_RESOURCE_DIR) / file;
    if (fs::is_regular_file(source, ec))
        return source.string();
    return {};
}

} // namespace delta

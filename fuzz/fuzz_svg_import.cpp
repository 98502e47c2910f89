// libFuzzer target: SVG import must never crash or hang, whatever the bytes.
#include "core/program/svg_import.h"

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    delta::SvgImportOptions options;
    options.mmPerUnit = 1.0;
    options.toleranceMm = 0.5; // keeps flattening of huge curves bounded in the time limit
    const delta::SvgImport r = delta::importSvg(std::string_view(reinterpret_cast<const char*>(data), size), options);
    if (r.sketch)
        (void)delta::flatten(*r.sketch, 0.5);
    return 0;
}

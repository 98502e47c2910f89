// SVG import of the common subset (path, polyline, polygon, line, rect, circle, ellipse, transforms) into a Sketch.
//
// A small XML reader of its own (elements and attributes; comments, processing instructions,
// DOCTYPE and CDATA skipped; text ignored): core does not use Qt. What is drawn: every subpath
// becomes one polyline (closed by Z), curves flattened within the tolerance in millimetres.
#pragma once

#include "core/base/error.h"
#include "core/program/sketch.h"

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

struct SvgImportOptions {
    double toleranceMm = 0.05;       // curves to chords
    std::optional<double> mmPerUnit; // user unit size; unset: from width/height and viewBox, else 96 dpi (CSS px)
    bool flipY = true;               // SVG's Y points down, the bed's Y up
    bool centre = false;             // move the drawing's bounding-box centre to the origin ...
    Eigen::Vector2d offsetMm{0, 0};  // ... then shift by this
};

struct SvgImport {
    std::optional<Sketch> sketch;      // set only when there were no errors
    std::vector<Error> errors;         // file, line, why: "<source>:7: <path> d: expected a number at 'x'"
    std::vector<std::string> warnings; // elements or attributes that were ignored
};

SvgImport importSvg(std::string_view text, const SvgImportOptions& options = {},
                    const std::string& sourceName = "<svg>");
SvgImport importSvgFile(const std::string& path, const SvgImportOptions& options = {});

} // namespace delta

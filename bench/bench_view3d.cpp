// Benchmark of the 3D view: a 1,000,000-segment job from G-code to the first frame, and orbit frame rate at 1280×800
// (run under xvfb-run).
//
// Prints: the G-code parse time (for reference), the time from the parsed program to the first
// rendered frame (scene build + GPU upload + draw), and frames per second while orbiting, with
// the job shown and the effector moving. The orbit is an interaction as a mouse drag is one
// (VtkWidget::setInteracting): the scene draws its decimated path (level of detail) unless
// `--lod off`; the first orbit frame, which builds and uploads it, is reported on its own, and so
// is the still full-quality frame after the orbit. Timing by steady_clock; a benchmark, not a test.
#include "core/profile/robot_profile.h"
#include "core/program/gcode_parser.h"
#include "ui/view3d/vtk_widget.h"
#include "ui/view3d/workspace_scene.h"

#include <QApplication>
#include <QCommandLineParser>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

// LeakSanitizer (sanitizer builds): Mesa/VTK's GLX set-up keeps memory until exit; not ours.
extern "C" const char* __lsan_default_suppressions() {
    return "leak:XGetVisualInfo\nleak:libdbus-1.so\n";
}

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
}

// A drawing job of `segments` moves: rows of a hatch over the bed with pen lifts between rows,
// so the path mixes drawing and travel moves as a real drawing does.
std::string hatchJob(long segments) {
    std::string g;
    g.reserve(std::size_t(segments) * 24);
    g += "G21\nG90\nG0 X-60 Y-60 Z110\n";
    long n = 1;
    const int perRow = 500;
    int row = 0;
    char buf[96];
    while (n < segments) {
        const double y = -60 + std::fmod(row * 0.25, 120.0);
        std::snprintf(buf, sizeof buf, "G0 X-60 Y%.3f Z110\nG1 Z100 F600\n", y);
        g += buf;
        n += 2;
        for (int i = 1; i <= perRow && n < segments; ++i, ++n) {
            const double x = -60 + 120.0 * i / perRow;
            std::snprintf(buf, sizeof buf, "G1 X%.3f Y%.3f F1200\n", x, y + ((i & 1) ? 0.1 : 0.0));
            g += buf;
        }
        g += "G1 Z110\n";
        ++n;
        ++row;
    }
    return g;
}

} // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0); // lines out even if a sanitizer ends the process
    QApplication app(argc, argv);
    QCommandLineParser cli;
    cli.addHelpOption();
    QCommandLineOption segOpt("segments", "moves in the job", "n", "1000000");
    QCommandLineOption framesOpt("frames", "frames to orbit (at least 2)", "n", "240");
    QCommandLineOption sizeOpt("size", "window size WxH", "WxH", "1280x800");
    QCommandLineOption msaaOpt("msaa", "multisamples per pixel (0: none, the view's default)", "n", "0");
    QCommandLineOption lodOpt("lod", "level of detail while orbiting: on (the default) or off", "on|off", "on");
    cli.addOptions({segOpt, framesOpt, sizeOpt, msaaOpt, lodOpt});
    cli.process(app);
    const long segments = cli.value(segOpt).toLong();
    const int frames = std::max(2, cli.value(framesOpt).toInt());
    const QStringList wh = cli.value(sizeOpt).split('x');
    const int width = wh.value(0).toInt(), height = wh.value(1).toInt();

    const std::string text = hatchJob(segments);
    const auto t0 = Clock::now();
    const delta::GcodeParse parsed = delta::parseGcode(text);
    const auto t1 = Clock::now();
    if (!parsed.ok()) {
        std::fprintf(stderr, "bench_view3d: the generated job does not parse:\n%s\n", parsed.errorText("job").c_str());
        return 1;
    }

    delta::ui::VtkWidget view;
    view.setMultiSamples(cli.value(msaaOpt).toInt());
    delta::ui::WorkspaceScene scene(view.renderer(), delta::RobotProfile::thesisPrototype());
    scene.setLevelOfDetailEnabled(cli.value(lodOpt) != QLatin1String("off"));
    view.resize(width, height);
    view.show();
    QCoreApplication::processEvents();
    view.renderNow(); // window and GL context up before the clock starts
    if (!view.isRendering()) {
        std::fprintf(stderr, "bench_view3d: needs an X display with OpenGL (run under xvfb-run)\n");
        return 1;
    }

    const auto t2 = Clock::now();
    scene.setProgram(parsed.program);
    scene.setProgress(parsed.program.steps.size() / 3);
    view.renderNow();
    const auto t3 = Clock::now();

    // Orbit: 1.5° per frame, the effector moving along the job, progress advancing; the camera
    // is interacting, as during a mouse drag.
    const std::size_t steps = parsed.program.steps.size();
    auto orbitFrame = [&](int f) {
        view.orbit(1.5, 0);
        const std::size_t done = steps / 3 + std::size_t(f) * (steps / 3) / std::size_t(std::max(1, frames));
        scene.setProgress(done);
        scene.setEffectorPosition(parsed.program.steps[done].target);
        view.renderNow();
    };
    view.setInteracting(true);
    const auto t4 = Clock::now();
    orbitFrame(0); // builds (lazily) and uploads the decimated path
    const auto t5 = Clock::now();
    const bool decimated = scene.lastPathDrawn() == delta::ui::WorkspaceScene::PathDrawn::Decimated;
    double worstMs = 0;
    for (int f = 1; f < frames; ++f) {
        const auto fs = Clock::now();
        orbitFrame(f);
        worstMs = std::max(worstMs, ms(Clock::now() - fs));
    }
    const auto t6 = Clock::now();
    const double orbitFps = (frames - 1) / (ms(t6 - t5) / 1000.0);
    view.setInteracting(false);
    const auto t7 = Clock::now();
    view.renderNow();
    const auto t8 = Clock::now();
    const bool fullWhenStill = scene.lastPathDrawn() == delta::ui::WorkspaceScene::PathDrawn::Full;

    std::printf("bench_view3d: %zu segments (%zu steps), window %dx%d, %s, %d× MSAA\n", scene.segmentCount(),
                parsed.program.steps.size(), width, height, qPrintable(QGuiApplication::platformName()),
                view.multiSamples());
    std::printf("  parse G-code (%.1f MB):              %8.1f ms\n", double(text.size()) / 1e6, ms(t1 - t0));
    std::printf("  program -> first frame:              %8.1f ms\n", ms(t3 - t2));
    if (scene.levelOfDetailEnabled())
        std::printf("  level of detail: %zu segments (tolerance %.3f mm), built in %.1f ms, %s while orbiting\n",
                    scene.buildLevelOfDetail(), scene.levelOfDetailToleranceMm(), scene.levelOfDetailBuildMs(),
                    decimated ? "drawn" : "NOT drawn");
    else
        std::printf("  level of detail: off (the full path while orbiting)\n");
    std::printf("  first orbit frame:                   %8.1f ms\n", ms(t5 - t4));
    std::printf("  orbit: %d frames                   %8.1f frames/s (worst frame %.1f ms)\n", frames - 1, orbitFps,
                worstMs);
    std::printf("  still frame after the orbit:         %8.1f ms (%s path)\n", ms(t8 - t7),
                fullWhenStill ? "full" : "NOT the full");
    std::printf("  GL errors %d, VTK messages %d\n", view.glErrorCount(), delta::ui::VtkWidget::vtkMessageCount());
    if (scene.levelOfDetailEnabled() && (!decimated || !fullWhenStill))
        return 3;
    return view.glErrorCount() == 0 ? 0 : 2;
}

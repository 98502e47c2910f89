// StudioWindow: composed in the order the application composes it, closed in the reverse order.
#include "studio_window.h"

#include "ui/connection/connection_panel.h"

using namespace delta;

void StudioWindow::compose() {
    close();
    const RobotProfile profile = RobotProfile::thesisPrototype();
    session = std::make_unique<device::RobotSession>(profile);
    streamer = std::make_unique<device::JobStreamer>(session.get());
    sketch = std::make_unique<ui::SketchModel>();
    ui::Services services;
    services.session = session.get();
    services.streamer = streamer.get();
    services.sketch = sketch.get();
    services.profile = profile;
    window = std::make_unique<ui::MainWindow>(services);
    window->connectionPanel()->setSimulationSpeed(8);
}

void StudioWindow::close() {
    window.reset();
    sketch.reset();
    streamer.reset();
    session.reset();
}

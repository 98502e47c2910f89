// saveFileName: QFileDialog::getSaveFileName that adds the chosen filter's suffix ("*.csv" → ".csv")
// to a name typed without one (the platform dialogs do not always do it).
#pragma once

#include <QString>

class QWidget;

namespace delta::ui {

// Empty when the user cancels.
QString saveFileName(QWidget* parent, const QString& caption, const QString& dir, const QString& filter);
// The path with the first suffix of `filter` ("CSV (*.csv)") added when the file name has none.
QString withFilterSuffix(const QString& path, const QString& filter);

} // namespace delta::ui

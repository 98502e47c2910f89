// saveFileName: the save dialog plus the suffix of the filter the user chose.
#include "ui/common/save_file_dialog.h"

#include <QFileDialog>
#include <QFileInfo>
#include <QRegularExpression>

namespace delta::ui {

QString withFilterSuffix(const QString& path, const QString& filter) {
    if (path.isEmpty() || !QFileInfo(path).suffix().isEmpty())
        return path;
    static const QRegularExpression firstPattern(QStringLiteral("\\*\\.([A-Za-z0-9_]+)"));
    const QRegularExpressionMatch m = firstPattern.match(filter);
    return m.hasMatch() ? path + QLatin1Char('.') + m.captured(1) : path;
}

QString saveFileName(QWidget* parent, const QString& caption, const QString& dir, const QString& filter) {
    QString selected = filter.section(QStringLiteral(";;"), 0, 0);
    const QString path = QFileDialog::getSaveFileName(parent, caption, dir, filter, &selected);
    return withFilterSuffix(path, selected.isEmpty() ? filter : selected);
}

} // namespace delta::ui

#pragma once

#include <memory>

#include <QPlainTextEdit>

namespace ats::gui {

/// The log panel (ARCHITECTURE.md §5.6): a sink on the core loggers' shared sink, so every
/// subsystem's messages (`daq`, `sim`, `rig`, `db`, `model`, `gui`) appear here as they are
/// logged, from any thread; warnings and errors in colour. The sink is removed with the panel.
class LogPanel : public QPlainTextEdit {
  Q_OBJECT
 public:
  explicit LogPanel(QWidget* parent = nullptr);
  ~LogPanel() override;

 signals:
  void lineLogged(const QString& line, int level);  ///< from the logging thread (queued)

 private:
  void append(const QString& line, int level);

  class Sink;
  std::shared_ptr<Sink> sink_;
};

}  // namespace ats::gui

#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <QWidget>

#include "gui/display_units.h"

class QComboBox;
class QLabel;
class QLineEdit;
class QPlainTextEdit;
class QPushButton;
class QTableView;
class QTextBrowser;
class QTimer;

namespace ats::db {
class Database;
class RunStore;
struct RunRecord;
}  // namespace ats::db

namespace ats::gui {

class Plot;
class RunsModel;

/// The engineer's runs browser (issue 7 §2): a sortable, filterable table of the stored runs
/// (date, operator, bag, target, standoff, pressure, orifice, status, peak velocity, score,
/// tags) paged from the database so it stays fast at 10 000 runs; open a run; overlay the
/// selected runs (e.g. a standoff series) with a legend; edit notes and tags (audited); export
/// CSV or ISO-MME; delete with confirmation. Keys: Ctrl+F to the search, Enter opens, Delete
/// deletes (asking first), Ctrl+A selects all for the overlay.
///
/// Object names for tests and screenshots: `filterText`, `filterStatus`, `runsTable`, `open`,
/// `overlay`, `exportCsv`, `exportMme`, `delete`, `notes`, `tags`, `saveAnnotations`, plots
/// `overlayVelocityPlot`, `overlayPressurePlot`, label `runCount`. Also: filters
/// `filterOperator`, `filterBag`, `filterStandoffMin`, `filterStandoffMax` (display units);
/// `exportPlot`, `reportPdf` (the printable report), `fit` (fit the model to the selection);
/// the opened run's `details`; labels `message` (what an action did, or the error) and
/// `readOnlyNotice`.
///
/// The database is opened read-write (for notes, tags and deletes); a file that fell back to
/// read-only, or that cannot be written, is browsed read-only with the edits disabled and the
/// reason shown. Database errors are shown in `message` with what to do, never thrown.
class RunsBrowser : public QWidget {
  Q_OBJECT
 public:
  /// The most runs drawn at once (their colours repeat after six).
  static constexpr int kMaxOverlay = 12;

  RunsBrowser(std::string databasePath, QWidget* parent = nullptr);
  ~RunsBrowser() override;

  /// Asks where to export one run (or the plots, or the report), starting from `suggested` (a
  /// path whose suffix says the format: .csv, .zip, .png, .pdf); an empty answer cancels. Default:
  /// QFileDialog. Replaceable (tests, scripted use).
  std::function<QString(const QString& suggested)> askExportPath;
  /// Asks the folder for the exports of several runs (each `run-<id>.csv` or
  /// `run-<id>-mme.zip`); an empty answer cancels. Default: QFileDialog.
  std::function<QString(const QString& suggested)> askExportFolder;
  /// Asks a yes/no question (before a delete). Default: QMessageBox::question.
  std::function<bool(const QString& question)> confirm;
  /// Who edits notes and tags, for the audit trail. Default: the login name ($USER).
  QString editor;

  /// The bag case (a *.case.json) that predicts a run with no stored prediction whose setup
  /// names no case file that exists; empty (the default): such runs are drawn without a model.
  void setDefaultCasePath(std::string path) { defaultCasePath_ = std::move(path); }

  RunsModel* model() const { return model_; }
  /// Edits (notes, tags, delete) are disabled: the database could only be opened read-only.
  bool readOnly() const { return readOnly_; }
  /// The runs of the selected rows, in table order.
  std::vector<std::int64_t> selectedRuns() const;
  /// The run shown in the details panel, 0 if none.
  std::int64_t openedRun() const { return opened_; }
  /// The runs drawn in the plots, in legend order.
  const std::vector<std::int64_t>& overlaidRuns() const { return overlaid_; }
  /// The text of the `message` label: what the last action did, or its error.
  QString message() const;

  /// The legend name of a run's measured curve ("run 12 · 4.0 in") and of its model curve.
  static QString curveName(const db::RunRecord& run);
  static QString modelCurveName(const db::RunRecord& run);

 public slots:
  /// Re-reads the list (after a shot, an import, a delete).
  void refresh();
  /// Applies the filter fields now (they also apply themselves 200 ms after the last change).
  void applyFilter();
  /// Shows `run` in the details panel with its notes and tags, and draws it unless it is
  /// already in the overlay.
  void openRun(qint64 run);
  /// Opens the current (or first selected) row's run.
  void openSelected();
  /// Draws the selected runs (at most kMaxOverlay), measured solid and model dashed.
  void overlaySelected();
  void overlayRuns(const std::vector<std::int64_t>& runs);
  void exportSelectedCsv();
  void exportSelectedMme();
  /// Writes both overlay plots (PNG, SVG or PDF; P2 beside, `-p2` added to the name).
  void exportPlots();
  /// The printable PDF report of the opened run (else the current row's), asked where.
  void saveReportPdf();
  /// Asks the model bench to fit the selected runs (fitRequested).
  void requestFit();
  /// Stores the opened run's notes and tags (audited with `editor`).
  void saveAnnotations();
  /// Deletes the selected runs after `confirm`.
  void deleteSelected();

 signals:
  void runOpened(qint64 run);
  void overlayDrawn(int runs);
  /// "Fit model…" with these runs selected (the main window hands them to the model bench).
  void fitRequested(const std::vector<std::int64_t>& runs);

 private:
  /// The filter's and the plots' unit labels in the display units.
  void titleForDisplayUnits();
  /// The display units changed: typed standoffs converted, the overlay and the opened run
  /// drawn again.
  void applyDisplayUnits();
  /// A standoff filter's value in m (none when empty or not a number), typed in filterUnits_.
  std::optional<double> typedStandoff(const QLineEdit* edit) const;
  void openDatabase(const std::string& path);
  void buildUi();
  void scheduleFilter();
  void setEditable(bool editable);
  void showInfo(const QString& text);
  void showError(const QString& what, const std::exception& error);
  void showProblem(const QString& text);
  void drawRuns(const std::vector<db::RunRecord>& runs);
  void drawRun(const db::RunRecord& run, int index, QStringList* problems);
  void showDetails(const db::RunRecord& run);
  void clearDetails();
  enum class Format { Csv, Mme };
  void exportSelected(Format format);
  std::vector<std::int64_t> targetRuns() const;
  void updateButtons();

  std::string databasePath_;
  std::unique_ptr<db::Database> database_;
  std::unique_ptr<db::RunStore> store_;
  bool readOnly_ = false;
  std::string defaultCasePath_;
  QString exportFolder_;
  std::int64_t opened_ = 0;
  std::vector<std::int64_t> overlaid_;

  RunsModel* model_ = nullptr;
  QTimer* filterTimer_ = nullptr;
  QLineEdit* filterText_ = nullptr;
  QComboBox* filterStatus_ = nullptr;
  QLineEdit* filterOperator_ = nullptr;
  QLineEdit* filterBag_ = nullptr;
  QLineEdit* filterStandoffMin_ = nullptr;
  QLineEdit* filterStandoffMax_ = nullptr;
  QLabel* filterStandoffLabel_ = nullptr;
  UnitSystem filterUnits_ = DisplayUnits::instance().system();  ///< what the standoffs are typed in
  QLabel* runCount_ = nullptr;
  QTableView* table_ = nullptr;
  QPushButton* open_ = nullptr;
  QPushButton* overlay_ = nullptr;
  QPushButton* exportCsv_ = nullptr;
  QPushButton* exportMme_ = nullptr;
  QPushButton* exportPlot_ = nullptr;
  QPushButton* reportPdf_ = nullptr;
  QPushButton* fit_ = nullptr;
  QPushButton* delete_ = nullptr;
  QTextBrowser* details_ = nullptr;
  QPlainTextEdit* notes_ = nullptr;
  QLineEdit* tags_ = nullptr;
  QPushButton* saveAnnotations_ = nullptr;
  QLabel* message_ = nullptr;
  QLabel* readOnlyNotice_ = nullptr;
  Plot* velocityPlot_ = nullptr;
  Plot* pressurePlot_ = nullptr;
};

}  // namespace ats::gui

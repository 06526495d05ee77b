#include "gui/runs_browser.h"

#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <optional>

#include <QApplication>
#include <QComboBox>
#include <QDir>
#include <QDoubleValidator>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QShortcut>
#include <QSignalBlocker>
#include <QSplitter>
#include <QTableView>
#include <QTextBrowser>
#include <QTimer>
#include <QVBoxLayout>

#include "analysis/shot_analysis.h"
#include "db/database.h"
#include "db/exchange.h"
#include "db/run_store.h"
#include "gui/display_units.h"
#include "gui/plot.h"
#include "gui/run_report.h"
#include "gui/runs_model.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/log.h"
#include "rig/shot_products.h"

namespace ats::gui {
namespace {

/// A filter field's text as the browser wrote it on a unit switch, and its exact value in m.
constexpr const char* kWrittenText = "writtenText";
constexpr const char* kWrittenSi = "writtenSi";

/// A standoff in a curve's name: "4.0 in", "102 mm".
QString standoffLabel(double metres) {
  const DisplayUnits& units = DisplayUnits::instance();
  const int digits = units.system() == UnitSystem::Lab ? 1 : 0;
  return QString("%1 %2")
      .arg(units.fromSi(Quantity::Length, metres), 0, 'f', digits)
      .arg(units.unit(Quantity::Length));
}

using nlohmann::json;

/// Filters apply this long after the last keystroke, so typing does not query at every key.
constexpr int kFilterDebounceMs = 200;
/// Curves longer than this are drawn min/max-decimated (rig::plotDecimation): no peak is lost.
constexpr std::size_t kMaxCurvePoints = 20000;

QString qs(const std::string& s) {
  return QString::fromStdString(s);
}

QString esc(const std::string& s) {
  return qs(s).toHtmlEscaped();
}

/// The login name for the audit trail: $USER, else the password database's name of this uid.
QString loginName() {
  const QString user = qEnvironmentVariable("USER");
  if (!user.isEmpty())
    return user;
  if (const passwd* entry = ::getpwuid(::getuid()); entry != nullptr && entry->pw_name)
    return QString::fromLocal8Bit(entry->pw_name);
  return "unknown";
}

/// The wait cursor while the browser reads or writes the database.
class BusyCursor {
 public:
  BusyCursor() { QApplication::setOverrideCursor(Qt::WaitCursor); }
  ~BusyCursor() { QApplication::restoreOverrideCursor(); }
  BusyCursor(const BusyCursor&) = delete;
  BusyCursor& operator=(const BusyCursor&) = delete;
};

std::optional<double> numberAt(const json& j, const char* pointer) {
  const json::json_pointer p(pointer);
  if (!j.is_object() || !j.contains(p) || !j.at(p).is_number())
    return std::nullopt;
  return j.at(p).get<double>();
}

bool endsWith(const std::string& s, const char* suffix) {
  const std::string t(suffix);
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

QString number(double value, int digits) {
  return QString::number(value, 'f', digits);
}

QString si(double value) {
  return QString::number(value, 'g', 6);
}

/// A setup value in the lab's units with SI beside, by the unit its key names.
QString setupValueText(const std::string& key, const json& value) {
  if (value.is_boolean())
    return value.get<bool>() ? "yes" : "no";
  if (value.is_string())
    return esc(value.get<std::string>());
  if (!value.is_number())
    return esc(value.dump());
  const double x = value.get<double>();
  const DisplayUnits& units = DisplayUnits::instance();
  if (endsWith(key, "_gauge_Pa"))
    return units.text(Quantity::GaugePressure, x, 2);
  if (endsWith(key, "_Pa"))
    return units.text(Quantity::Pressure, x, 2);
  if (endsWith(key, "_m_s"))
    return units.text(Quantity::Velocity, x, 2);
  if (endsWith(key, "_m"))
    return units.text(Quantity::Length, x, 3);
  if (endsWith(key, "_m2"))
    return units.text(Quantity::Area, x, 4);
  if (endsWith(key, "_m3"))
    return si(x * 1000) + " L (" + si(x) + " m³)";
  if (endsWith(key, "_kg"))
    return si(x) + " kg";
  return si(x);
}

/// A setup key as a reader says it: "orifice_diameter_m" → "orifice diameter" (the value
/// carries the unit).
QString keyText(const std::string& key) {
  std::string k = key;
  for (const char* suffix :
       {"_gauge_Pa", "_Pa", "_m_s", "_m2", "_m3", "_m", "_kg", "_K", "_s", "_Hz"}) {
    if (endsWith(k, suffix) && k.size() > std::string(suffix).size()) {
      k.resize(k.size() - std::string(suffix).size());
      break;
    }
  }
  std::replace(k.begin(), k.end(), '_', ' ');
  return esc(k);
}

/// The setup as rows, one group per object ("target": name, mass, standoff …).
void setupRows(const json& j, const std::string& key, int depth, QString* rows) {
  const QString indent = QString("&nbsp;").repeated(2 * depth);
  if (!j.is_object()) {
    *rows += "<tr><td>" + indent + keyText(key) + "&nbsp;</td><td>" + setupValueText(key, j) +
             "</td></tr>";
    return;
  }
  if (!key.empty())
    *rows += "<tr><td colspan='2'>" + indent + "<b>" + esc(key) + "</b></td></tr>";
  for (const auto& [child, value] : j.items())
    setupRows(value, child, key.empty() ? depth : depth + 1, rows);
}

QString section(const QString& title) {
  return "<h4 style='margin-bottom:2px'>" + title + "</h4>";
}

/// The model's curves of a stored prediction (series `t_s`, `v_target_m_s`, `p_bag_gauge_Pa`).
struct ModelCurves {
  std::vector<double> timeS, velocityMS, bagPressurePa;
};

std::optional<ModelCurves> storedModel(const db::PredictionRecord& p) {
  const auto column = [&](const char* name) {
    const auto at = std::find(p.columns.begin(), p.columns.end(), name);
    return at == p.columns.end() ? -1 : static_cast<int>(at - p.columns.begin());
  };
  const int t = column("t_s");
  const int v = column("v_target_m_s");
  const int p2 = column("p_bag_gauge_Pa");
  const std::size_t width = p.columns.size();
  if (t < 0 || v < 0 || width == 0)
    return std::nullopt;
  ModelCurves curves;
  for (std::size_t row = 0; (row + 1) * width <= p.series.size(); ++row) {
    const double* values = &p.series[row * width];
    curves.timeS.push_back(values[t]);
    curves.velocityMS.push_back(values[v]);
    if (p2 >= 0)
      curves.bagPressurePa.push_back(values[p2]);
  }
  return curves;
}

/// The case that predicts a run without a stored prediction: the setup's `bag.case` when it is
/// a file that exists, else `fallback` (none when empty), with the setup's `bag.leak_area_m2`
/// (as `ats report` does).
std::optional<model::Case> caseOf(const json& setup, const std::string& fallback) {
  std::string path = fallback;
  const json::json_pointer casePointer("/bag/case");
  if (setup.is_object() && setup.contains(casePointer) && setup.at(casePointer).is_string()) {
    const std::string named = setup.at(casePointer).get<std::string>();
    std::error_code ec;
    if (!named.empty() && std::filesystem::is_regular_file(named, ec))
      path = named;
  }
  if (path.empty())
    return std::nullopt;
  std::vector<std::string> overrides;
  if (const auto leak = numberAt(setup, "/bag/leak_area_m2"))
    overrides.push_back("bag.leak_area_m2=" + json(*leak).dump());
  return model::loadCase(path, overrides);
}

/// `values` scaled, in ms and the lab unit, decimated beyond kMaxCurvePoints.
/// The curve of `values` (SI) in the display unit of `quantity` against ms from T0.
void setCurve(Plot* plot, const QString& name, const std::vector<double>& timeS,
              const std::vector<double>& values, Quantity quantity, const QPen& pen) {
  const double perUnit = toSi(DisplayUnits::instance().system(), quantity, 1.0);
  const std::size_t n = std::min(timeS.size(), values.size());
  std::vector<double> x, y;
  const auto add = [&](std::size_t i) {
    x.push_back(timeS[i] * 1000);
    y.push_back(values[i] / perUnit);
  };
  if (n <= kMaxCurvePoints) {
    for (std::size_t i = 0; i < n; ++i)
      add(i);
  } else {
    for (const std::size_t i : rig::plotDecimation(values, 0, n, kMaxCurvePoints))
      add(i);
  }
  plot->setCurve(name, x, y, pen);
}

QString runList(const std::vector<std::int64_t>& runs) {
  QStringList ids;
  for (const auto id : runs)
    ids << QString::number(id);
  return ids.join(", ");
}

std::vector<std::string> tagsFrom(const QString& text) {
  std::vector<std::string> tags;
  for (const QString& part : text.split(',')) {
    const std::string tag = part.trimmed().toStdString();
    if (!tag.empty() && std::find(tags.begin(), tags.end(), tag) == tags.end())
      tags.push_back(tag);
  }
  return tags;
}

QString tagsText(const std::vector<std::string>& tags) {
  QStringList words;
  for (const auto& tag : tags)
    words << qs(tag);
  return words.join(", ");
}

QString fileFilterFor(const QString& suggested) {
  const QString suffix = QFileInfo(suggested).suffix().toLower();
  if (suffix == "csv")
    return "CSV (*.csv);;All files (*)";
  if (suffix == "zip")
    return "ISO-MME archive (*.zip);;All files (*)";
  if (suffix == "pdf")
    return "PDF document (*.pdf);;All files (*)";
  return "PNG image (*.png);;SVG drawing (*.svg);;PDF document (*.pdf)";
}

}  // namespace

RunsBrowser::RunsBrowser(std::string databasePath, QWidget* parent)
    : QWidget(parent), editor(loginName()), databasePath_(std::move(databasePath)) {
  askExportPath = [this](const QString& suggested) {
    return QFileDialog::getSaveFileName(this, "Export", suggested, fileFilterFor(suggested));
  };
  askExportFolder = [this](const QString& suggested) {
    return QFileDialog::getExistingDirectory(this, "Export the runs to the folder", suggested);
  };
  confirm = [this](const QString& question) {
    return QMessageBox::question(this, "Delete", question, QMessageBox::Yes | QMessageBox::No,
                                 QMessageBox::No) == QMessageBox::Yes;
  };
  exportFolder_ = QDir::homePath();
  buildUi();
  openDatabase(databasePath_);
  model_->setStore(store_.get());
  setEditable(!readOnly_);
  updateButtons();
}

RunsBrowser::~RunsBrowser() {
  // The model reads through the store: detach it before the store goes.
  model_->setStore(nullptr);
}

void RunsBrowser::openDatabase(const std::string& path) {
  const auto openIn = [&](db::OpenMode mode) {
    database_ = std::make_unique<db::Database>(db::Database::open(path, mode));
    store_ = std::make_unique<db::RunStore>(*database_);
  };
  QString notice;
  try {
    openIn(db::OpenMode::ReadWrite);
    if (database_->readOnly()) {
      notice = "The database failed its check (" + qs(database_->report().quickCheckMessage) +
               ") and is open read-only: notes, tags and deletes are disabled. Export what you "
               "need, then restore a backup (ats db backup makes one).";
    }
  } catch (const db::Error& e) {
    if (e.kind() != db::Error::Kind::ReadOnly) {
      showError("Cannot open the database " + qs(path), e);
      readOnly_ = true;
      return;
    }
    try {
      openIn(db::OpenMode::ReadOnly);
      notice = "The database cannot be written (" + errorText(e) +
               "): it is open read-only, so notes, tags and deletes are disabled.";
    } catch (const std::exception& again) {
      showError("Cannot open the database " + qs(path), again);
      readOnly_ = true;
      return;
    }
  } catch (const std::exception& e) {
    showError("Cannot open the database " + qs(path), e);
    readOnly_ = true;
    return;
  }
  readOnly_ = !notice.isEmpty();
  readOnlyNotice_->setText(notice);
  readOnlyNotice_->setVisible(readOnly_);
}

void RunsBrowser::buildUi() {
  model_ = new RunsModel(this);
  filterTimer_ = new QTimer(this);
  filterTimer_->setSingleShot(true);
  filterTimer_->setInterval(kFilterDebounceMs);
  connect(filterTimer_, &QTimer::timeout, this, &RunsBrowser::applyFilter);

  // Filters.
  const auto lineEdit = [this](const char* name, const QString& placeholder, int width) {
    auto* edit = new QLineEdit(this);
    edit->setObjectName(name);
    edit->setPlaceholderText(placeholder);
    edit->setClearButtonEnabled(true);
    if (width > 0)
      edit->setMaximumWidth(width);
    connect(edit, &QLineEdit::textChanged, this, &RunsBrowser::scheduleFilter);
    return edit;
  };
  filterText_ = lineEdit("filterText", "Search notes, tags, operator, bag, target, UUID", 0);
  filterText_->setToolTip("Free text, anywhere in notes, tags, operator, bag, target or UUID");
  filterStatus_ = new QComboBox(this);
  filterStatus_->setObjectName("filterStatus");
  filterStatus_->addItem("any status", QString());
  for (const auto status :
       {db::RunStatus::Complete, db::RunStatus::Aborted, db::RunStatus::Misfire,
        db::RunStatus::Fault, db::RunStatus::Interrupted, db::RunStatus::Acquiring}) {
    filterStatus_->addItem(db::toString(status), QString(db::toString(status)));
  }
  connect(filterStatus_, qOverload<int>(&QComboBox::currentIndexChanged), this,
          &RunsBrowser::scheduleFilter);
  filterOperator_ = lineEdit("filterOperator", "operator", 120);
  filterOperator_->setToolTip("Exactly this operator");
  filterBag_ = lineEdit("filterBag", "bag", 120);
  filterBag_->setToolTip("Exactly this bag id");
  filterStandoffMin_ = lineEdit("filterStandoffMin", "min", 70);
  filterStandoffMax_ = lineEdit("filterStandoffMax", "max", 70);
  for (QLineEdit* edit : {filterStandoffMin_, filterStandoffMax_}) {
    auto* validator = new QDoubleValidator(0, 1000, 3, edit);
    validator->setNotation(QDoubleValidator::StandardNotation);
    validator->setLocale(QLocale::c());
    edit->setValidator(validator);
  }
  filterStandoffLabel_ = new QLabel(this);
  runCount_ = new QLabel(this);
  runCount_->setObjectName("runCount");
  connect(model_, &RunsModel::totalChanged, this, [this](qint64 total) {
    runCount_->setText(total == 1 ? QString("1 run") : QString("%1 runs").arg(total));
    updateButtons();
  });
  connect(model_, &RunsModel::failed, this,
          [this](const QString& text) { showProblem("Cannot read the runs list: " + text); });

  auto* filters = new QHBoxLayout;
  filters->addWidget(filterText_, 3);
  filters->addWidget(filterStatus_);
  filters->addWidget(filterOperator_);
  filters->addWidget(filterBag_);
  filters->addWidget(filterStandoffLabel_);
  filters->addWidget(filterStandoffMin_);
  filters->addWidget(filterStandoffMax_);
  filters->addWidget(runCount_);

  // The table.
  table_ = new QTableView(this);
  table_->setObjectName("runsTable");
  table_->setModel(model_);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  table_->setAlternatingRowColors(true);
  table_->setWordWrap(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->hide();
  table_->verticalHeader()->setSectionResizeMode(QHeaderView::Fixed);
  table_->verticalHeader()->setDefaultSectionSize(fontMetrics().height() + 6);
  QHeaderView* header = table_->horizontalHeader();
  header->setSectionsClickable(true);
  header->setSortIndicatorShown(true);
  header->setSortIndicator(model_->sortColumn(), model_->sortOrder());
  header->setStretchLastSection(true);
  // Widths from a typical cell, never from the data (that would read every page).
  const char* const kWidest[RunsModel::ColumnCount] = {
      "00000",    "0000-00-00 00:00", "operator",    "Bag A #0000", "target name", "Standoff (in)",
      "P (psig)", "Orifice (in)",     "interrupted", "v (ft/s)",    "Score",       "tags"};
  for (int c = 0; c < RunsModel::ColumnCount; ++c)
    header->resizeSection(c, std::max(fontMetrics().horizontalAdvance(kWidest[c]),
                                      fontMetrics().horizontalAdvance(RunsModel::columnTitle(c))) +
                                 24);
  connect(header, &QHeaderView::sortIndicatorChanged, this,
          [this, header](int column, Qt::SortOrder order) {
            if (!RunsModel::sortKeyOf(column)) {
              // Not sortable (no SQL sort key): the indicator stays where the sort is.
              const QSignalBlocker block(header);
              header->setSortIndicator(model_->sortColumn(), model_->sortOrder());
              return;
            }
            BusyCursor busy;
            model_->sort(column, order);
          });
  connect(table_, &QTableView::doubleClicked, this, [this](const QModelIndex& index) {
    if (const auto id = model_->runIdAt(index.row()); id != 0)
      openRun(id);
  });
  connect(table_->selectionModel(), &QItemSelectionModel::selectionChanged, this,
          &RunsBrowser::updateButtons);
  connect(model_, &QAbstractItemModel::modelReset, this, &RunsBrowser::updateButtons);
  auto* enter =
      new QShortcut(QKeySequence(Qt::Key_Return), table_, nullptr, nullptr, Qt::WidgetShortcut);
  connect(enter, &QShortcut::activated, this, &RunsBrowser::openSelected);
  auto* del = new QShortcut(QKeySequence::Delete, table_, nullptr, nullptr, Qt::WidgetShortcut);
  connect(del, &QShortcut::activated, this, &RunsBrowser::deleteSelected);
  // Ctrl+F while the browser is shown (a hidden tab's shortcut does not fire).
  auto* find = new QShortcut(QKeySequence::Find, this);
  connect(find, &QShortcut::activated, this, [this] {
    filterText_->setFocus(Qt::ShortcutFocusReason);
    filterText_->selectAll();
  });

  // Actions.
  const auto button = [this](const char* name, const QString& text, const QString& tip,
                             void (RunsBrowser::*slot)()) {
    auto* b = new QPushButton(text, this);
    b->setObjectName(name);
    b->setToolTip(tip);
    connect(b, &QPushButton::clicked, this, slot);
    return b;
  };
  open_ = button("open", "&Open",
                 "Show the run's setup, events, counters, notes and tags "
                 "(Enter, or double-click a row)",
                 &RunsBrowser::openSelected);
  overlay_ = button("overlay", "O&verlay",
                    "Draw the selected runs (Ctrl/Shift-click to select several) with their "
                    "model predictions",
                    &RunsBrowser::overlaySelected);
  exportCsv_ = button("exportCsv", "Export &CSV", "Export the selected runs as CSV",
                      &RunsBrowser::exportSelectedCsv);
  exportMme_ = button("exportMme", "Export ISO-&MME", "Export the selected runs as ISO-MME (.zip)",
                      &RunsBrowser::exportSelectedMme);
  exportPlot_ = button("exportPlot", "Export &plots", "Save the overlay plots as PNG, SVG or PDF",
                       &RunsBrowser::exportPlots);
  reportPdf_ = button("reportPdf", "&Report PDF…",
                      "Save the printable report of the opened (or current) run as PDF: plots, "
                      "setup, checklist, metrics — the same as `ats report RUN --format pdf`",
                      &RunsBrowser::saveReportPdf);
  fit_ = button("fit", "&Fit model…",
                "Fit the model's parameters to the selected runs in the model bench",
                &RunsBrowser::requestFit);
  delete_ = button("delete", "&Delete…", "Delete the selected runs (asks first)",
                   &RunsBrowser::deleteSelected);
  auto* actions = new QHBoxLayout;
  for (QPushButton* b : {open_, overlay_, exportCsv_, exportMme_, exportPlot_, reportPdf_, fit_})
    actions->addWidget(b);
  actions->addStretch(1);
  actions->addWidget(delete_);

  message_ = new QLabel(this);
  message_->setObjectName("message");
  message_->setWordWrap(true);
  message_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  readOnlyNotice_ = new QLabel(this);
  readOnlyNotice_->setObjectName("readOnlyNotice");
  readOnlyNotice_->setWordWrap(true);
  readOnlyNotice_->setStyleSheet(
      "QLabel { background: #fff3cd; color: #664d03; padding: 4px; border: 1px solid #e0c36a; }");
  readOnlyNotice_->hide();

  // The opened run.
  details_ = new QTextBrowser(this);
  details_->setObjectName("details");
  details_->setPlaceholderText("Open a run (Enter or double-click) to see its details.");
  notes_ = new QPlainTextEdit(this);
  notes_->setObjectName("notes");
  notes_->setPlaceholderText("Notes");
  notes_->setMaximumHeight(fontMetrics().height() * 5);
  tags_ = new QLineEdit(this);
  tags_->setObjectName("tags");
  tags_->setPlaceholderText("tags, comma-separated");
  saveAnnotations_ =
      button("saveAnnotations", "&Save notes and tags",
             "Store the notes and tags (the edit is audited)", &RunsBrowser::saveAnnotations);
  auto* side = new QWidget(this);
  auto* sideLayout = new QVBoxLayout(side);
  sideLayout->setContentsMargins(0, 0, 0, 0);
  sideLayout->addWidget(details_, 1);
  auto* annotations = new QFormLayout;
  annotations->addRow("Notes", notes_);
  annotations->addRow("Tags", tags_);
  sideLayout->addLayout(annotations);
  sideLayout->addWidget(saveAnnotations_, 0, Qt::AlignRight);

  // The overlay.
  // Measured solid, model dashed (the legend names each).
  velocityPlot_ = new Plot("Target velocity", "time from T0 (ms)", "", this);
  velocityPlot_->setObjectName("overlayVelocityPlot");
  pressurePlot_ = new Plot("Bag pressure P2", "time from T0 (ms)", "", this);
  pressurePlot_->setObjectName("overlayPressurePlot");

  // The table above the plots, the opened run beside both (its events need the height).
  auto* plots = new QSplitter(Qt::Horizontal, this);
  plots->addWidget(velocityPlot_);
  plots->addWidget(pressurePlot_);
  auto* left = new QSplitter(Qt::Vertical, this);
  left->addWidget(table_);
  left->addWidget(plots);
  left->setSizes({420, 380});
  auto* main = new QSplitter(Qt::Horizontal, this);
  main->setObjectName("runsSplitter");
  main->addWidget(left);
  main->addWidget(side);
  main->setSizes({900, 340});
  side->setMinimumWidth(fontMetrics().horizontalAdvance("started  2026-12-12T09:41:07.123Z UTC") +
                        24);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(filters);
  layout->addWidget(readOnlyNotice_);
  layout->addWidget(main, 1);
  layout->addLayout(actions);
  layout->addWidget(message_);

  titleForDisplayUnits();
  connect(&DisplayUnits::instance(), &DisplayUnits::changed, this, &RunsBrowser::applyDisplayUnits);
}

void RunsBrowser::titleForDisplayUnits() {
  const DisplayUnits& units = DisplayUnits::instance();
  filterStandoffLabel_->setText(units.titled("Standoff", Quantity::Length));
  for (QLineEdit* edit : {filterStandoffMin_, filterStandoffMax_})
    edit->setToolTip("Standoff at least / at most, in " + units.unit(Quantity::Length) +
                     " (empty: any)");
  velocityPlot_->setAxisLabel(QwtPlot::yLeft, units.titled("velocity", Quantity::Velocity));
  pressurePlot_->setAxisLabel(QwtPlot::yLeft, units.titled("P2", Quantity::GaugePressure));
}

std::optional<double> RunsBrowser::typedStandoff(const QLineEdit* edit) const {
  const QVariant written = edit->property(kWrittenText);
  if (written.isValid() && !edit->text().isEmpty() && written.toString() == edit->text())
    return edit->property(kWrittenSi).toDouble();
  bool ok = false;
  const double shown = edit->text().trimmed().toDouble(&ok);
  return ok ? std::optional<double>(toSi(filterUnits_, Quantity::Length, shown)) : std::nullopt;
}

void RunsBrowser::applyDisplayUnits() {
  const UnitSystem next = DisplayUnits::instance().system();
  for (QLineEdit* edit : {filterStandoffMin_, filterStandoffMax_}) {
    const std::optional<double> si = typedStandoff(edit);
    if (!si)
      continue;
    const QSignalBlocker quiet(edit);  // the same filter, so no new query
    edit->setText(QLocale::c().toString(fromSi(next, Quantity::Length, *si), 'g', 4));
    // Kept exact while the text is not edited: 1.125 in is 28.575 mm, shown as 28.57.
    edit->setProperty(kWrittenText, edit->text());
    edit->setProperty(kWrittenSi, *si);
  }
  filterUnits_ = next;
  titleForDisplayUnits();
  const std::vector<std::int64_t> overlaid = overlaid_;
  const std::int64_t opened = opened_;
  if (!overlaid.empty())
    overlayRuns(overlaid);
  if (opened != 0 && store_) {
    try {
      showDetails(store_->load(opened));
    } catch (const std::exception& e) {
      showError(QString("Cannot show run %1 again").arg(opened), e);
    }
  }
}

QString RunsBrowser::message() const {
  return message_->text();
}

QString RunsBrowser::curveName(const db::RunRecord& run) {
  QString name = QString("run %1").arg(run.id);
  if (const auto standoff = numberAt(run.header.setup, "/target/standoff_m"))
    name += " · " + standoffLabel(*standoff);
  return name;
}

QString RunsBrowser::modelCurveName(const db::RunRecord& run) {
  return curveName(run) + " model";
}

void RunsBrowser::setEditable(bool editable) {
  notes_->setReadOnly(!editable);
  tags_->setReadOnly(!editable);
  updateButtons();
}

void RunsBrowser::updateButtons() {
  if (table_ == nullptr || saveAnnotations_ == nullptr)
    return;
  const bool selected = table_->selectionModel()->hasSelection();
  const bool target = selected || opened_ != 0;
  const bool usable = store_ != nullptr;
  open_->setEnabled(usable && (selected || table_->currentIndex().isValid()));
  overlay_->setEnabled(usable && selected);
  exportCsv_->setEnabled(usable && target);
  exportMme_->setEnabled(usable && target);
  exportPlot_->setEnabled(!overlaid_.empty());
  reportPdf_->setEnabled(usable && (opened_ != 0 || table_->currentIndex().isValid()));
  fit_->setEnabled(usable && selected);
  delete_->setEnabled(usable && target && !readOnly_);
  saveAnnotations_->setEnabled(usable && opened_ != 0 && !readOnly_);
}

void RunsBrowser::showInfo(const QString& text) {
  message_->setStyleSheet({});
  message_->setText(text);
}

void RunsBrowser::showProblem(const QString& text) {
  message_->setStyleSheet("QLabel { color: #b02020; }");
  message_->setText(text);
  log::get("gui")->warn("runs browser: {}", text.toStdString());
}

void RunsBrowser::showError(const QString& what, const std::exception& error) {
  showProblem(what + ": " + errorText(error));
}

void RunsBrowser::refresh() {
  BusyCursor busy;
  model_->reload();
}

void RunsBrowser::scheduleFilter() {
  filterTimer_->start();
}

void RunsBrowser::applyFilter() {
  filterTimer_->stop();
  db::RunFilter filter;
  const auto textOf = [](const QLineEdit* edit) -> std::optional<std::string> {
    const QString text = edit->text().trimmed();
    return text.isEmpty() ? std::nullopt : std::optional<std::string>(text.toStdString());
  };
  filter.text = textOf(filterText_);
  filter.operatorName = textOf(filterOperator_);
  filter.bag = textOf(filterBag_);
  filter.standoffMinM = typedStandoff(filterStandoffMin_);
  filter.standoffMaxM = typedStandoff(filterStandoffMax_);
  const QString status = filterStatus_->currentData().toString();
  if (!status.isEmpty())
    filter.status = db::runStatusFrom(status.toStdString());
  BusyCursor busy;
  model_->setFilter(filter);
}

std::vector<std::int64_t> RunsBrowser::selectedRuns() const {
  QModelIndexList rows = table_->selectionModel()->selectedRows();
  std::sort(rows.begin(), rows.end(),
            [](const QModelIndex& a, const QModelIndex& b) { return a.row() < b.row(); });
  std::vector<std::int64_t> runs;
  for (const QModelIndex& index : rows) {
    if (const auto id = model_->runIdAt(index.row()); id != 0)
      runs.push_back(id);
  }
  return runs;
}

std::vector<std::int64_t> RunsBrowser::targetRuns() const {
  std::vector<std::int64_t> runs = selectedRuns();
  if (runs.empty() && opened_ != 0)
    runs.push_back(opened_);
  return runs;
}

void RunsBrowser::openSelected() {
  std::int64_t id = 0;
  const QModelIndex current = table_->currentIndex();
  if (current.isValid() && table_->selectionModel()->isRowSelected(current.row(), {}))
    id = model_->runIdAt(current.row());
  if (id == 0) {
    const auto runs = selectedRuns();
    if (!runs.empty())
      id = runs.front();
  }
  if (id == 0 && current.isValid())
    id = model_->runIdAt(current.row());
  if (id == 0) {
    showInfo("Select a run to open.");
    return;
  }
  openRun(id);
}

void RunsBrowser::openRun(qint64 run) {
  if (!store_)
    return;
  BusyCursor busy;
  db::RunRecord record;
  try {
    record = store_->load(run);
  } catch (const std::exception& e) {
    showError(QString("Cannot open run %1").arg(run), e);
    return;
  }
  showDetails(record);
  if (std::find(overlaid_.begin(), overlaid_.end(), run) == overlaid_.end()) {
    std::vector<db::RunRecord> one;
    one.push_back(std::move(record));
    drawRuns(one);
  } else {
    showInfo(QString("Run %1 opened.").arg(run));
  }
  emit runOpened(run);
}

void RunsBrowser::clearDetails() {
  opened_ = 0;
  details_->clear();
  notes_->clear();
  tags_->clear();
  updateButtons();
}

void RunsBrowser::showDetails(const db::RunRecord& run) {
  opened_ = run.id;
  const db::RunHeader& h = run.header;
  QString html = QString("<h3 style='margin-bottom:2px'>Run %1 — %2</h3>")
                     .arg(run.id)
                     .arg(esc(db::toString(run.status)));
  html += "<table cellspacing='0' cellpadding='1'>";
  const auto row = [&html](const QString& key, const QString& value) {
    html += "<tr><td><i>" + key + "</i>&nbsp;</td><td>" + value + "</td></tr>";
  };
  row("started", esc(h.startedUtc) + " UTC");
  row("ended", esc(run.endedUtc) + " UTC");
  row("operator", esc(h.operatorName));
  row("UUID", esc(h.uuid));
  row("sample rate", QString("%1 Hz, %2 scans, %3 pre-trigger")
                         .arg(h.sampleRateHz)
                         .arg(run.scanCount())
                         .arg(h.pretriggerScans));
  row("fire scan", run.fireScan ? QString("%1 (%2)").arg(*run.fireScan).arg(esc(run.fireScanSource))
                                : QString("none"));
  row("T0 scan", run.t0Scan ? QString::number(*run.t0Scan) : QString("not stored"));
  QStringList channels;
  for (const auto& c : run.channels)
    channels << esc(c.name) + " (" + esc(c.role) + ", " + esc(c.unit) + ")";
  row("channels", channels.join(", "));
  html += "</table>";

  html += section("Setup") + "<table cellspacing='0' cellpadding='1'>";
  setupRows(h.setup, "", 0, &html);
  html += "</table>";

  std::vector<db::DerivedRecord> derived;
  std::vector<db::AuditEntry> audit;
  try {
    derived = store_->derived(run.id);
    audit = store_->audit(run.id);
  } catch (const std::exception& e) {
    showError(QString("Cannot read the results of run %1").arg(run.id), e);
  }
  if (!derived.empty()) {
    const json& m = derived.back().metrics;
    html += section("Results") + "<table cellspacing='0' cellpadding='1'>";
    if (const auto v = numberAt(m, "/peak_target_velocity_m_s"))
      row("peak velocity", setupValueText("_m_s", *v));
    if (const auto v = numberAt(m, "/model_peak_target_velocity_m_s"))
      row("model peak velocity", setupValueText("_m_s", *v));
    if (const auto s = numberAt(m, "/iso18571/velocity"))
      row("ISO 18571 velocity", number(*s, 3));
    if (const auto s = numberAt(m, "/iso18571/bag_pressure"))
      row("ISO 18571 P2", number(*s, 3));
    row("by", esc(derived.back().producer) + ", " + esc(derived.back().filterClass) + " " +
                  esc(derived.back().filterVariant) + ", " + esc(derived.back().createdUtc));
    if (m.contains("problems") && m["problems"].is_array()) {
      for (const auto& problem : m["problems"])
        row("problem", esc(problem.is_string() ? problem.get<std::string>() : problem.dump()));
    }
    html += "</table>";
  }

  html += section("Counters");
  if (run.counters.empty()) {
    html += "none";
  } else {
    html += "<table cellspacing='0' cellpadding='1'>";
    for (const auto& [name, value] : run.counters) {
      const QString style = value != 0 ? " style='background:#ffe0e0'" : "";
      html += "<tr" + style + "><td>" + esc(name) + "&nbsp;</td><td align='right'>" +
              QString::number(value) + "</td></tr>";
    }
    html += "</table>";
  }

  html += section("Events") + "<table cellspacing='0' cellpadding='1'>";
  for (const auto& e : run.events) {
    html += "<tr><td>" + esc(e.utc) + "&nbsp;</td><td align='right'>" +
            (e.scan >= 0 ? QString::number(e.scan) : QString()) + "&nbsp;</td><td>" + esc(e.kind) +
            "&nbsp;</td><td>" + esc(e.message) + "</td></tr>";
  }
  html += "</table>";

  if (!audit.empty()) {
    html += section("Edits") + "<table cellspacing='0' cellpadding='1'>";
    for (const auto& a : audit) {
      html += "<tr><td>" + esc(a.utc) + "&nbsp;</td><td>" + esc(a.editor) + "&nbsp;</td><td>" +
              esc(a.field) + "&nbsp;</td><td>" + esc(a.before) + " → " + esc(a.after) +
              "</td></tr>";
    }
    html += "</table>";
  }
  details_->setHtml(html);
  notes_->setPlainText(qs(h.notes));
  tags_->setText(tagsText(h.tags));
  updateButtons();
}

void RunsBrowser::overlaySelected() {
  overlayRuns(selectedRuns());
}

void RunsBrowser::overlayRuns(const std::vector<std::int64_t>& runs) {
  if (!store_)
    return;
  if (runs.empty()) {
    showInfo("Select the runs to overlay (Ctrl- or Shift-click several rows).");
    return;
  }
  std::vector<std::int64_t> drawn(runs.begin(),
                                  runs.begin() + std::min<std::size_t>(runs.size(), kMaxOverlay));
  BusyCursor busy;
  std::vector<db::RunRecord> records;
  try {
    records = store_->loadOverlay(drawn, {});
  } catch (const std::exception& e) {
    showError("Cannot overlay runs " + runList(drawn), e);
    return;
  }
  drawRuns(records);
  if (runs.size() > drawn.size()) {
    showInfo(message() +
             QString(" (the first %1 of the %2 selected runs)").arg(drawn.size()).arg(runs.size()));
  }
}

void RunsBrowser::drawRuns(const std::vector<db::RunRecord>& runs) {
  velocityPlot_->clearCurves();
  pressurePlot_->clearCurves();
  overlaid_.clear();
  QStringList problems;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    drawRun(runs[i], static_cast<int>(i), &problems);
    overlaid_.push_back(runs[i].id);
  }
  QString text = runs.size() == 1 ? QString("Run %1 drawn.").arg(runs.front().id)
                                  : QString("Runs %1 overlaid.").arg(runList(overlaid_));
  if (problems.isEmpty()) {
    showInfo(text);
  } else {
    // The data's own limits (no T0, no model), not failures of the browser: shown, not logged.
    message_->setStyleSheet("QLabel { color: #8a5a00; }");
    message_->setText(text + " " + problems.join("; "));
  }
  updateButtons();
  emit overlayDrawn(static_cast<int>(runs.size()));
}

void RunsBrowser::drawRun(const db::RunRecord& run, int index, QStringList* problems) {
  const QString name = curveName(run);
  const QString runName = QString("run %1").arg(run.id);
  std::optional<analysis::ShotAnalysis> shot;
  try {
    shot = analysis::analyzeShot(rig::shotDataOf(run));
    setCurve(velocityPlot_, name, shot->timeS, shot->velocityMS, Quantity::Velocity,
             measuredPen(index));
    setCurve(pressurePlot_, name, shot->timeS, shot->p2Pa, Quantity::GaugePressure,
             measuredPen(index));
  } catch (const std::exception& e) {
    *problems << runName + ": no analysis (" + errorText(e) + ")";
  }

  std::optional<ModelCurves> model;
  try {
    const auto predictions = store_->predictions(run.id);
    if (!predictions.empty())
      model = storedModel(predictions.back());
  } catch (const std::exception& e) {
    *problems << runName + ": cannot read its prediction (" + errorText(e) + ")";
  }
  if (!model && shot) {
    try {
      if (const auto shotCase = caseOf(run.header.setup, defaultCasePath_)) {
        const rig::ShotProducts products = rig::computeProducts(run, *shotCase);
        if (products.prediction) {
          const analysis::Prediction& p = *products.prediction;
          model = ModelCurves{p.timeS, p.velocityMS, p.bagPressurePa};
        } else if (!products.problems.empty()) {
          *problems << runName + ": " + qs(products.problems.back());
        }
      }
    } catch (const std::exception& e) {
      *problems << runName + ": no model (" + errorText(e) + ")";
    }
  }
  if (!model)
    return;
  const QString modelName = modelCurveName(run);
  setCurve(velocityPlot_, modelName, model->timeS, model->velocityMS, Quantity::Velocity,
           modelPen(index));
  if (!model->bagPressurePa.empty()) {
    setCurve(pressurePlot_, modelName, model->timeS, model->bagPressurePa, Quantity::GaugePressure,
             modelPen(index));
  }
}

void RunsBrowser::exportSelectedCsv() {
  exportSelected(Format::Csv);
}

void RunsBrowser::exportSelectedMme() {
  exportSelected(Format::Mme);
}

void RunsBrowser::exportSelected(Format format) {
  if (!store_)
    return;
  const std::vector<std::int64_t> runs = targetRuns();
  if (runs.empty()) {
    showInfo("Select the runs to export.");
    return;
  }
  const auto fileName = [format](std::int64_t run) {
    return QString("run-%1%2").arg(run).arg(format == Format::Csv ? ".csv" : "-mme.zip");
  };
  std::vector<std::pair<std::int64_t, QString>> targets;
  QString where;
  if (runs.size() == 1) {
    const QString path = askExportPath(QDir(exportFolder_).filePath(fileName(runs.front())));
    if (path.isEmpty())
      return;
    targets.emplace_back(runs.front(), path);
    exportFolder_ = QFileInfo(path).absolutePath();
    where = path;
  } else {
    const QString folder = askExportFolder(exportFolder_);
    if (folder.isEmpty())
      return;
    for (const auto run : runs)
      targets.emplace_back(run, QDir(folder).filePath(fileName(run)));
    exportFolder_ = folder;
    where = folder;
  }
  BusyCursor busy;
  for (const auto& [run, path] : targets) {
    try {
      const db::RunRecord record = store_->load(run);
      if (format == Format::Csv)
        db::exportCsv(record, path.toStdString());
      else
        db::exportMme(record, path.toStdString());
    } catch (const std::exception& e) {
      showError(QString("Cannot export run %1 to %2").arg(run).arg(path), e);
      return;
    }
  }
  const QString what = format == Format::Csv ? "CSV" : "ISO-MME";
  showInfo(runs.size() == 1
               ? QString("Run %1 exported as %2 to %3").arg(runs.front()).arg(what, where)
               : QString("%1 runs exported as %2 to %3").arg(runs.size()).arg(what, where));
}

void RunsBrowser::exportPlots() {
  if (overlaid_.empty()) {
    showInfo("Overlay runs first, then export the plots.");
    return;
  }
  const QString path = askExportPath(QDir(exportFolder_).filePath("overlay-velocity.png"));
  if (path.isEmpty())
    return;
  const QFileInfo info(path);
  const QString pressurePath =
      info.dir().filePath(info.completeBaseName() + "-p2." + info.suffix());
  QString error;
  if (!velocityPlot_->exportTo(path, &error) || !pressurePlot_->exportTo(pressurePath, &error)) {
    showProblem("Cannot export the plots: " + error);
    return;
  }
  exportFolder_ = info.absolutePath();
  showInfo("Plots exported to " + path + " and " + pressurePath);
}

void RunsBrowser::saveReportPdf() {
  const std::int64_t run = opened_ != 0 ? opened_ : model_->runIdAt(table_->currentIndex().row());
  if (!store_ || run <= 0)
    return;
  const QString path =
      askExportPath(QDir(exportFolder_).filePath(QString("run-%1-report.pdf").arg(run)));
  if (path.isEmpty())
    return;
  BusyCursor busy;
  try {
    const db::RunRecord record = store_->load(run);
    const std::optional<model::Case> shotCase = caseOf(record.header.setup, defaultCasePath_);
    rig::ShotProducts products;
    if (shotCase)
      products = rig::computeProducts(record, *shotCase);
    else
      products.problems.push_back("no model prediction: the run's bag case file is not found");
    writeRunReportPdf(record, products, path.toStdString());
  } catch (const std::exception& e) {
    showError(QString("Cannot write the report of run %1").arg(run), e);
    return;
  }
  exportFolder_ = QFileInfo(path).absolutePath();
  showInfo(QString("Report of run %1 saved to %2").arg(run).arg(path));
}

void RunsBrowser::requestFit() {
  const std::vector<std::int64_t> runs = selectedRuns();
  if (!runs.empty())
    emit fitRequested(runs);
}

void RunsBrowser::saveAnnotations() {
  if (!store_ || opened_ == 0 || readOnly_)
    return;
  const std::string notes = notes_->toPlainText().toStdString();
  const std::vector<std::string> tags = tagsFrom(tags_->text());
  const std::string who = editor.toStdString();
  BusyCursor busy;
  try {
    store_->setNotes(opened_, notes, who);
    store_->setTags(opened_, tags, who);
  } catch (const std::exception& e) {
    showError(QString("Cannot save the notes and tags of run %1").arg(opened_), e);
    return;
  }
  const std::int64_t run = opened_;
  model_->reload();
  try {
    showDetails(store_->load(run));  // the edit now in its audit trail
  } catch (const std::exception& e) {
    showError(QString("Cannot read run %1 again").arg(run), e);
    return;
  }
  showInfo(QString("Notes and tags of run %1 saved (edited by %2).").arg(run).arg(editor));
}

void RunsBrowser::deleteSelected() {
  if (!store_ || readOnly_)
    return;
  const std::vector<std::int64_t> runs = targetRuns();
  if (runs.empty()) {
    showInfo("Select the runs to delete.");
    return;
  }
  const QString question =
      (runs.size() == 1 ? QString("Delete run %1?").arg(runs.front())
                        : QString("Delete %1 runs (%2)?").arg(runs.size()).arg(runList(runs))) +
      " Their samples, events, results, notes and edit history go with them; this cannot be "
      "undone.";
  if (!confirm(question)) {
    showInfo("Nothing deleted.");
    return;
  }
  BusyCursor busy;
  std::vector<std::int64_t> deleted;
  QString failure;
  for (const auto run : runs) {
    try {
      store_->remove(run);
      deleted.push_back(run);
    } catch (const std::exception& e) {
      failure = QString("Cannot delete run %1: ").arg(run) + errorText(e);
      break;
    }
  }
  const auto wasDeleted = [&deleted](std::int64_t run) {
    return std::find(deleted.begin(), deleted.end(), run) != deleted.end();
  };
  if (wasDeleted(opened_))
    clearDetails();
  if (std::any_of(overlaid_.begin(), overlaid_.end(), wasDeleted)) {
    velocityPlot_->clearCurves();
    pressurePlot_->clearCurves();
    overlaid_.clear();
  }
  model_->reload();
  if (!failure.isEmpty()) {
    showProblem(failure);
    return;
  }
  showInfo(deleted.size() == 1 ? QString("Run %1 deleted.").arg(deleted.front())
                               : QString("Runs %1 deleted.").arg(runList(deleted)));
}

}  // namespace ats::gui

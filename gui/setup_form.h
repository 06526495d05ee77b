#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <QString>
#include <QWidget>

#include "daq/rig_file.h"
#include "gui/display_units.h"
#include "rig/shot_setup.h"

class QLabel;
class QLineEdit;
class QToolButton;

namespace ats::gui {

/// The shot screen's setup form (issue 7 §1): each value in the display units (psig and in, or
/// kPag and mm; the target mass in kg) with its value in the other system beside it, validated as
/// typed by rig::validateSetup, each problem shown in red on its own field (`<field>Error`) and
/// never clamped; and the model's prediction of the peak target velocity and the peak bag pressure
/// for the setup
/// (`predictedVelocity`, `predictedP2`), rerun whenever a value the model uses changes.
///
/// Object names: fields `operator`, `bagId`, `bagCase` (+ `bagCaseBrowse`), `targetName`,
/// `targetMass`, `standoff`, `pressure`, `orifice`, `diaphragm`, `vents`, `notes`; their SI
/// labels `<field>Si`; messages `<field>Error`, and `setupError` for a problem of no field
/// shown here (e.g. the leak area the setup file gives).
class SetupForm : public QWidget {
  Q_OBJECT
 public:
  SetupForm(const daq::RigFile& rig, const rig::ShotSetup& initial, QWidget* parent = nullptr);

  /// The setup the form describes, SI; a number that cannot be read is NaN (validateSetup then
  /// says so on its field). Fields the form does not show (rig file, tags, leak area) are the
  /// initial setup's.
  rig::ShotSetup setup() const;
  /// What validateSetup said of setup() after the last edit (empty: the setup may be checked).
  const std::vector<rig::FieldProblem>& problems() const { return problems_; }
  bool valid() const { return problems_.empty(); }
  QString operatorName() const;
  /// Read-only while a check or a shot runs (the controller keeps the setup it checked).
  void setEditable(bool editable);

 signals:
  /// After every edit, once the setup was validated (and predicted).
  void changed();

 private:
  struct Field {
    QLineEdit* edit = nullptr;
    QLabel* unit = nullptr;   ///< the unit typed in (numbers only)
    QLabel* si = nullptr;     ///< the value in the other system (numbers only)
    QLabel* error = nullptr;  ///< the field's problems, red; hidden when none
    int row = 0;              ///< in the form's grid
    /// The text the form wrote into a dimensional field and the exact SI value it stands for
    /// (6 significant digits are shown): kept until the text is edited, so that a setup at
    /// the rig's limit stays at it across a unit switch.
    std::optional<std::pair<QString, double>> shownSi;
  };

  Field& addField(const QString& name, const QString& label, const QString& unit,
                  const QString& text, const QString& tip, bool numeric);
  void validate();
  void updateSiLabels();
  /// The display units changed: the typed values are rewritten in the new units (the same SI
  /// values) and the unit labels follow.
  void changeUnits();
  void showUnitLabels();
  /// The SI value of a dimensional field (standoff, pressure, orifice) as typed in the form's
  /// units; NaN when it is not a number.
  double siValue(const QString& name) const;
  /// Writes `si` into the dimensional field `name` in the form's units.
  void showDimension(const QString& name, double si);
  void predict(const rig::ShotSetup& setup);
  /// The number in `name`'s field (QLocale C), NaN when it is not one.
  double number(const QString& name) const;

  daq::RigLimits limits_;
  rig::ShotSetup initial_;
  std::map<QString, Field> fields_;
  UnitSystem units_ = UnitSystem::Lab;  ///< the units the fields are typed in
  QWidget* formArea_ = nullptr;
  QToolButton* browse_ = nullptr;
  QLabel* setupError_ = nullptr;
  QLabel* predictedVelocity_ = nullptr;
  QLabel* predictedP2_ = nullptr;
  std::vector<rig::FieldProblem> problems_;
  std::optional<std::string> predictedFor_;  ///< the model inputs of the prediction shown
};

/// The form field (object name) that shows a problem of the setup key `key` (validateSetup's
/// `FieldProblem::field`), or an empty string for a key the form has no field for.
QString formFieldOf(const std::string& key);

}  // namespace ats::gui

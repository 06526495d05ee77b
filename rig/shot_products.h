#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/prediction.h"
#include "analysis/shot_analysis.h"
#include "db/run_record.h"
#include "db/run_store.h"
#include "model/parameters.h"

/// What a stored shot yields after acquisition (ARCHITECTURE.md §2): the analysis (zero, T0,
/// CFC filter, a → v → x, metrics), the model's prediction from the setup and the measured P1,
/// its ISO 18571 rating against the measurement, the records that store them, and the report.
namespace ats::rig {

/// What the stored products name as their producer (DerivedRecord::producer) and model
/// (PredictionRecord::modelVersion): the project's version, CMakeLists.txt `project(VERSION)`.
inline constexpr const char* kAnalysisProducer = "ats_analysis " ATS_PROJECT_VERSION;
inline constexpr const char* kModelVersion = "ats_model " ATS_PROJECT_VERSION;

/// The run's channels in engineering units by role, with its rate, pre-trigger, fire scan and
/// the setup's target mass: the input of analysis::analyzeShot.
analysis::ShotData shotDataOf(const db::RunRecord& run);

struct ShotProducts {
  std::optional<analysis::ShotAnalysis> analysis;
  std::optional<analysis::Prediction> prediction;
  /// Why a product is missing, in words for the user (e.g. "no T0: P2 never rose …").
  std::vector<std::string> problems;
};

/// Analyses `run` and predicts it from `shotCase` (the setup's case, rig::caseForSetup) with the
/// P1 measured at T0. Data that cannot be analysed (no T0, a channel missing) are recorded in
/// `problems`, never thrown.
ShotProducts computeProducts(const db::RunRecord& run, const model::Case& shotCase,
                             const analysis::AnalysisOptions& options = {});

/// The derived record: analysis::analysisJson plus `model_peak_target_velocity_m_s` and
/// `iso18571: {velocity, bag_pressure}` (the runs list reads its score from there), naming the
/// producer, the filter class and variant.
db::DerivedRecord derivedRecordOf(const ShotProducts& products);
/// The prediction record: the case it ran (as JSON), the model version, the series `t_s`
/// (from T0), `p_reservoir_gauge_Pa`, `p_bag_gauge_Pa`, `v_target_m_s`, and a summary with the
/// peak velocity and the ratings.
db::PredictionRecord predictionRecordOf(const ShotProducts& products);
/// Stores what exists of the two (nothing if the analysis failed).
void storeProducts(db::RunStore& store, std::int64_t run, const ShotProducts& products);

/// The run's report (rig::reportContent, report_content.h) as one self-contained HTML file
/// (inline SVG, no scripts, prints on A4): result and problems, setup, checklist, the plots
/// P1/P2 with the model, acceleration, velocity with the model, metrics in lab units with SI,
/// the ISO 18571 ratings, events, counters (non-zero anomalies highlighted) and channels.
/// Written atomically (a temporary file renamed).
void writeReport(const db::RunRecord& run, const ShotProducts& products, const std::string& path);

/// The `ats shot --json` object (CLI.md): run_id, status, sample_rate_Hz, samples_per_channel,
/// pretrigger_samples, channels (the measurement channels, without the loop-back),
/// peak_target_velocity_m_s, model_peak_target_velocity_m_s, iso18571 {velocity, bag_pressure},
/// plus t0_s, fire_scan, counters, problems. Missing products are null.
nlohmann::json shotJson(const db::RunRecord& run, const ShotProducts& products);

// The report's plot maths (pure; report_content.cpp), public so that they are tested headless.

/// The axis tick step for `span`: the smallest 1, 2 or 5 × 10ⁿ that divides it into at most
/// `maxIntervals` intervals (1 for a span that is not positive and finite).
double niceTickStep(double span, int maxIntervals);
/// The scans of `values` in [first, last) that a plot draws: all of them when they are at most
/// `maxPoints`, else the minimum and the maximum of each of maxPoints / 2 equal buckets, in
/// scan order, so that no peak is lost. Non-finite values are never chosen.
std::vector<std::size_t> plotDecimation(const std::vector<double>& values, std::size_t first,
                                        std::size_t last, std::size_t maxPoints);

}  // namespace ats::rig

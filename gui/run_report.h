#pragma once

#include <string>

#include "db/run_record.h"
#include "rig/shot_products.h"

class QPagedPaintDevice;

/// The printable report of a stored run, painted with QPainter (QtGui only: no widgets, no Qwt),
/// so that the headless `ats report --format pdf` and the GUI share one renderer. Its content is
/// rig::reportContent (rig/report_content.h), the same the HTML report (rig::writeReport)
/// renders: title, result and problems, setup, checklist, the plots P1/P2 with the model,
/// acceleration, velocity with the model (vector graphics), metrics in the lab's units with SI
/// beside them, the ISO 18571 ratings, events, counters (non-zero anomalies in red) and channels.
///
/// Both functions need a QGuiApplication (or QApplication) to exist on the calling thread: fonts
/// come from the platform's font database. Headless, make one on the `offscreen` platform
/// (`-platform offscreen`), as `ats report` does.
namespace ats::gui {

/// Paints the report of `run` with its `products` (rig::computeProducts) on `device` (a
/// QPdfWriter, or a QPrinter in the GUI), on pages of the device's page size and margins, from
/// its current page on: content that runs past a page continues on a new one
/// (device.newPage()); table headings repeat. Returns the number of pages painted (at least 1).
/// Throws ats::Error when a painter cannot be opened on `device`.
int paintRunReport(QPagedPaintDevice& device, const db::RunRecord& run,
                   const rig::ShotProducts& products);

/// Writes the report of `run` as a PDF file at `path`: A4, 12 mm margins, the report's title as
/// the document title. Written atomically (a temporary file beside `path`, renamed over it when
/// complete), so a reader never sees half a report. Throws ats::Error naming the path and saying
/// what to do when the file cannot be written.
void writeRunReportPdf(const db::RunRecord& run, const rig::ShotProducts& products,
                       const std::string& path);

/// "ATS shot report: run 7, Bag A #1042, 2026-12-12T09:41:07.123Z": the PDF's title, and a name
/// for a print job.
std::string runReportTitle(const db::RunRecord& run);

}  // namespace ats::gui

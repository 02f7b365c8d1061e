"""sloshlab.analysis: align, score and report sloshing models against measurements.

Pure functions on time series (:class:`Series`); no dependency on the models, the
robot or the cameras. Plots and reports import matplotlib lazily.
"""

from sloshlab.analysis.alignment import (
    METHODS,
    Alignment,
    AlignmentError,
    align,
    align_manual,
    align_peak,
    align_xcorr,
    correlation_at,
    overlap,
    thesis_peak_window,
)
from sloshlab.analysis.series import (
    Repair,
    Series,
    check_unit_consistency,
    read_predictions,
    read_series_csv,
    repair_gaps,
    write_series_csv,
)

__all__ = [
    "METHODS",
    "Alignment",
    "AlignmentError",
    "Repair",
    "Series",
    "align",
    "align_manual",
    "align_peak",
    "align_xcorr",
    "check_unit_consistency",
    "correlation_at",
    "overlap",
    "read_predictions",
    "read_series_csv",
    "repair_gaps",
    "thesis_peak_window",
    "write_series_csv",
]

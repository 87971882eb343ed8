"""Summaries of sweep tables: one row per grid point."""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["summarize"]


def summarize(table: pd.DataFrame, by: list[str], metrics: dict[str, str]) -> pd.DataFrame:
    """Per grid point statistics of the metric columns.

    Parameters
    ----------
    table : DataFrame
        A sweep table (``results.parquet``).
    by : list of str
        Swept parameter columns to group on.
    metrics : dict of str to dtype
        Metric columns and their pandas dtypes. A ``boolean`` metric gives its
        fraction ``<col>_frac`` over the rows that ran; a numeric one gives
        ``<col>_mean``, ``_std``, ``_p25``, ``_median``, ``_p75`` over its
        non-missing values. Rows with ``status == 'error'`` are counted in
        ``errors`` and left out of the statistics.

    Returns
    -------
    DataFrame
        One row per group with ``tasks``, ``errors`` and the statistics.
    """
    ok = table[table["status"] != "error"]
    groups = table.groupby(by, sort=True)
    out = pd.DataFrame(
        {
            "tasks": groups.size(),
            "errors": groups["status"].agg(lambda s: int((s == "error").sum())),
        }
    )
    g = ok.groupby(by, sort=True)
    for col, dtype in metrics.items():
        if dtype == "string":
            continue
        if dtype == "boolean":
            out[f"{col}_frac"] = g[col].agg(lambda s: float(s.astype(float).mean()))
            continue
        vals = g[col].apply(lambda s: s.dropna().to_numpy(dtype=float))
        out[f"{col}_mean"] = vals.map(lambda v: float(np.mean(v)) if v.size else np.nan)
        out[f"{col}_std"] = vals.map(lambda v: float(np.std(v, ddof=1)) if v.size > 1 else np.nan)
        for q, name in ((25, "p25"), (50, "median"), (75, "p75")):
            out[f"{col}_{name}"] = vals.map(
                lambda v, q=q: float(np.percentile(v, q)) if v.size else np.nan
            )
    return out.reset_index()

"""Each thesis claim checked on a study's summary, with the measured reason of one that fails.

The claims and their checks are fessim.thesis.claims; the reasons, which build on those checks and may
read the runs' traces, are fessim.thesis.claim_reasons.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pandas as pd

from fessim.thesis.claim_reasons import EXPLANATIONS
from fessim.thesis.claims import CLAIMS, Missing
from fessim.reporting.report import ClaimResult


def check_claims(table: pd.DataFrame, claims: list[tuple[str, str, Callable]] = CLAIMS,
                 study_dir: Path | None = None) -> list[ClaimResult]:
    """Every claim of a claim list (the cycling one by default) evaluated on a study summary; a
    claim that fails carries its measured reason (fessim.thesis.claim_reasons, which may read the runs'
    traces in study_dir)."""
    results = []
    for figures, claim, check in claims:
        explanation = ""
        try:
            measured, holds = check(table)
            if not holds:
                explanation = explain(check, table, study_dir)
        except Missing as missing:
            measured, holds = f"missing run: {missing}", None
        except (ValueError, ZeroDivisionError) as error:
            measured, holds = f"cannot evaluate: {error}", None
        results.append(ClaimResult(figures, claim, measured, bool(holds) if holds is not None else None, explanation))
    return results


def explain(check: Callable, table: pd.DataFrame, study_dir: Path | None = None) -> str:
    """The measured reason a claim fails, from the same summary; what is missing if it cannot say."""
    reason = EXPLANATIONS.get(getattr(check, "__name__", ""))
    if reason is None:
        return "no explanation written for this claim"
    try:
        return reason(table, study_dir)
    except Missing as missing:
        return f"the reason needs the missing run {missing}"
    except (ValueError, ZeroDivisionError, KeyError) as error:
        return f"the reason cannot be computed: {error}"

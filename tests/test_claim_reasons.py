"""Every failed claim gets a measured reason; claims of two studies side by side."""

import pandas as pd

from fessim.thesis.claim_reasons import EXPLANATIONS
from fessim.thesis.claim_check import check_claims
from fessim.thesis.claims import CLAIMS, ROWING_CLAIMS, claims_side_by_side_markdown


def summary(rows):
    base = {"subject": "1.80 m", "seed": 0, "status": "completed", "reason": None, "run": "x"}
    return pd.DataFrame([{**base, **row} for row in rows])


def test_every_claim_has_a_reason():
    names = {check.__name__ for _, _, check in CLAIMS + ROWING_CLAIMS}
    assert names - set(EXPLANATIONS) == set()


def overshoots(torque_deg_s):
    return summary([{"controller": c, "environment": e, "overshoot_deg_s": torque_deg_s if e == "torque" else 60.0}
                    for c in ("qh-manual", "qh-pi1") for e in ("none", "noise", "torque")])


def test_a_failed_claim_carries_its_measured_reason():
    first = check_claims(overshoots(30.0))[0]
    assert first.holds is False
    # the torque runs are named with their values; 2 N m/(rad/s) x 250 deg/s = 8.7 N m
    assert "qh-manual torque 30" in first.explanation and "8.7 N m" in first.explanation
    held = check_claims(overshoots(55.0))[0]
    assert held.holds is True and held.explanation == ""


def test_claims_side_by_side_count_what_holds_in_each_column():
    fails, holds = check_claims(overshoots(30.0))[:1], check_claims(overshoots(55.0))[:1]
    text = claims_side_by_side_markdown({"equipment fessim": fails, "equipment lab-2016": holds})
    header, _, row, total = text.splitlines()
    assert header.count("holds") == 2 and "equipment lab-2016" in header
    assert "| no |" in row and "| yes |" in row
    assert total.count("**0 of 1**") == 1 and total.count("**1 of 1**") == 1

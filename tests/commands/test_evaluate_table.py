"""The table `meshgrasp evaluate --poses` prints (meshgrasp.commands._evaluate_poses)."""

from __future__ import annotations

import math

from meshgrasp.commands._evaluate_poses import table


def _summary(positives: float, negatives: float) -> dict:
    return {"poses": 4, "file": "mug.h5", "format": "acronym-h5", "object": "mug",
            "faces": 12, "scale": 1.0, "max_width": 0.08, "pad": "finger", "pad_points": 9,
            "collides": 0, "no_contact": 0, "scored": 4, "success_rate": {"0.2": 0.5},
            "friction": 0.5, "force_closure": 2,
            "labels": {"source": "grasps/qualities/flex/object_in_gripper", "positive": 4,
                       "agreement": 0.5, "closure_of_positives": positives,
                       "closure_of_negatives": negatives},
            "seconds": {"read": 0.1, "load": 0.1, "evaluate": 0.1}}


def test_a_file_whose_labels_are_all_one_kind_reads_no_negatives_or_positives_not_nan():
    (line,) = [ln for ln in table(_summary(0.5, math.nan)).splitlines()
               if ln.startswith("labels")]
    assert line.endswith("(closure of positives 50.0 %, no negatives)")
    (line,) = [ln for ln in table(_summary(math.nan, 0.25)).splitlines()
               if ln.startswith("labels")]
    assert line.endswith("(no positives, closure of negatives 25.0 %)")


def test_the_labels_line_shows_both_rates_when_there_are_both():
    text = table(_summary(0.75, 0.125))
    assert "agrees with the label on 50.0 % (closure of positives 75.0 %, of negatives " \
           "12.5 %)" in text

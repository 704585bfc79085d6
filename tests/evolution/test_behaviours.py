"""Re-recording shipped outcomes after an engine change (evolution.behaviours.rerecord)."""

import json
import os
import shutil

import evolution.behaviours as beh


def test_rerecord_fixes_a_stale_outcome_and_keeps_the_runs_own(tmp_path, monkeypatch):
    """A manifest entry whose recorded outcome no longer matches what the engine gives is set to the
    measured outcome, with the run's own kept as success_at_evolution and the note attached; an
    entry that matches is left exactly as it was."""
    real = beh.manifest()
    for name in ("swim", "swim-left"):
        for ext in (".npz", ".log.jsonl"):
            shutil.copyfile(os.path.join(beh.SHIPPED, name + ext), tmp_path / (name + ext))
    stale = {k: dict(real[k]) for k in ("swim", "swim-left")}
    truth = list(stale["swim"]["success"])
    stale["swim"]["success"] = [not s for s in truth]
    (tmp_path / "manifest.json").write_text(json.dumps(stale))
    monkeypatch.setattr(beh, "SHIPPED", str(tmp_path))
    changed = beh.rerecord("a test note")
    assert changed == {"swim": ([not s for s in truth], truth)}
    after = beh.manifest()
    assert after["swim"]["success"] == truth
    assert after["swim"]["success_at_evolution"] == [not s for s in truth]
    assert after["swim"]["rerecorded"] == "a test note"
    assert after["swim-left"] == stale["swim-left"]

"""The platform fingerprint under which shipped outcomes are recorded (evolution/platform.py)."""

from evolution.behaviours import manifest
from evolution.compose import composition_manifest
from evolution.platform import cpu_name, fingerprint, platforms


def test_the_fingerprint_is_a_deterministic_hash_of_the_step():
    """Computed twice from scratch in one process (new simulators, same inputs), the fingerprint is
    the same 16 hex digits: the step is deterministic on one machine, which is what makes a
    per-platform record of outcomes exact."""
    a = fingerprint()  # computed here, or earlier in this session, and kept for test_shipped*
    assert a == fingerprint(cached=False)
    assert len(a) == 16 and int(a, 16) >= 0
    assert cpu_name()


def test_every_recorded_platform_covers_every_shipped_outcome():
    """Each platform on record has the outcomes of every shipped behaviour and every composition
    with a manifest entry, one per evaluation condition, as many as the manifests list."""
    compositions = composition_manifest()
    behaviours = manifest()
    assert platforms(), "no platform recorded: python -m evolution.platform record NOTE"
    for fp, entry in platforms().items():
        assert sorted(entry["behaviours"]) == sorted(behaviours), fp
        for name, got in entry["behaviours"].items():
            assert len(got) == len(behaviours[name]["success"]), (fp, name)
        assert sorted(entry["compositions"]) == sorted(compositions), fp
        for name, got in entry["compositions"].items():
            assert len(got["success"]) == len(compositions[name]["success"]) == len(got["behaviours"]), (fp, name)
